"""The recording options the commands share, importable without rerun-sdk
(an optional extra): which episodes get a recording, and the file layout."""

RRD_MODES = ("all", "failures", "none")
RRD_LAYOUTS = ("cell", "episode")  # one .rrd per cell holding its episodes, or one each

"""The claim record and its vocabulary of statuses and qualifiers."""

from __future__ import annotations

from dataclasses import asdict, dataclass

STATUSES = (
    "reproduced",
    "not reproduced",
    "underpowered",
    "inconsistent within the paper",
    "untestable",
)
QUALIFIERS = {
    "": "",
    "not unique": "the paper's choice attains the optimum, and so do others",
    "from observing the IV": "the method wins by reading the IV's action; the "
    "same circuit without it does not",
}


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and what the reproduction found."""

    id: str
    claim: str
    status: str
    numbers: str
    evidence: str
    test: str
    qualifier: str = ""

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"claim {self.id}: unknown status {self.status!r}")
        if self.qualifier not in QUALIFIERS:
            raise ValueError(f"claim {self.id}: unknown qualifier {self.qualifier!r}")
        if not self.test:
            raise ValueError(f"claim {self.id}: name the test behind the verdict")

    def to_dict(self) -> dict:
        return asdict(self)

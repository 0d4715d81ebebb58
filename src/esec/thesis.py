"""The figures the thesis prints that esec sets its own results beside, in one place.

Each constant names where the thesis prints it: the section, table or figure, and the line
of the dissertation's text (``l. N``: the line in the OCR'd text that is esec's
specification). Percentages are in percent, as printed. Only numbers esec *compares
against* live here; the rules esec applies (thresholds, the grammar's productions) stay with
the code that applies them.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Final, NamedTuple

__all__ = [
    "AR_TRANSITIONS",
    "CLASSIFICATION",
    "LIBRARY",
    "PREDICTION",
    "TABLE_2",
    "TABLE_3",
    "TABLE_5_1",
    "TABLE_5_1_TOTAL",
    "LibraryFigures",
    "NoiseReduction",
]


class NoiseReduction(NamedTuple):
    """Grammar-based noise reduction on the MANIAC set (§5.1, Table 2)."""

    false_events: int  # l. 1217: "In total there were 749 false events"
    detection_rate: float  # l. 1194 (Table 2 "Average"), l. 1219
    correction_rate: float  # of the detected errors; l. 1194, l. 1219
    false_positive_rate: float  # l. 1219: "FPR=0%"
    false_negative_rate: float  # l. 1219: "FNR=47.25%"
    #: l. 1195-1202: action -> (detection rate, correction rate).
    per_class: Mapping[str, tuple[float, float]]


TABLE_2: Final = NoiseReduction(
    false_events=749,
    detection_rate=52.75,
    correction_rate=64.12,
    false_positive_rate=0.0,
    false_negative_rate=47.25,
    per_class=MappingProxyType({
        "uncover": (48.0, 53.0), "put_over": (33.0, 61.0), "stir": (57.0, 49.0),
        "chop": (62.0, 53.0), "cut": (75.0, 66.0), "push": (32.0, 84.0),
        "take_down": (59.0, 75.0), "put_on_top": (56.0, 72.0),
    }),
)

#: Appendix A, Table 3 (l. 1429-1449): the probability of each transition between
#: relations in the thesis' library, transcribed cell by cell from its tab-separated
#: columns. OCR repairs: Cyrillic "О", "Ве", "нт" read as O, Be, HT; "\\mathbf{x}" as X; the
#: header's first cell "ne proc" is debris. Printed values are kept even where a row does
#: not sum to 1 (U: 1.0048; MA: 1.1136, whose HT, FMT and GC cells repeat the S row's) or
#: disagrees with eq. 12 (In → Be, Sa → O, MA → FMT are in the table, not in eq. 12).
TABLE_3: Final[Mapping[str, Mapping[str, float]]] = MappingProxyType({
    "U": {"U": 0.8995, "T": 0.0249, "N": 0.0085, "X": 0.0028, "Ar": 0.0099, "Ab": 0.0205,
          "Be": 0.0004, "In": 0.0007, "Sa": 0.006, "HT": 0.0198, "FMT": 0.0038,
          "GC": 0.0007, "MA": 0.0007, "S": 0.0066},
    "T": {"T": 0.8077, "N": 0.1813, "A": 0.0110},
    "N": {"T": 0.0405, "N": 0.9558, "A": 0.0037},
    "A": {"A": 1.0},
    "X": {"X": 1.0},
    "O": {"Ab": 1.0},
    "Ar": {"A": 0.0047, "O": 0.1643, "Ar": 0.7934, "Ab": 0.0376},
    "Ab": {"A": 0.0082, "X": 0.0049, "O": 0.0770, "Ar": 0.0279, "Ab": 0.8738, "In": 0.0082},
    "Be": {"Ar": 0.1111, "Be": 0.8889},
    "In": {"Ab": 0.1111, "Be": 0.1111, "In": 0.7778},
    "Sa": {"O": 0.0714, "Ab": 0.2857, "Sa": 0.6429},
    "Q": {"S": 1.0},
    "HT": {"A": 0.0074, "X": 0.0148, "HT": 0.6370, "FMT": 0.0556, "MT": 0.1185,
           "MA": 0.1593, "S": 0.0074},
    "FMT": {"A": 0.0417, "X": 0.0417, "HT": 0.3125, "FMT": 0.2917, "MA": 0.2500,
            "S": 0.0625},
    "MT": {"HT": 0.5517, "MT": 0.3621, "MA": 0.0862},
    "GC": {"A": 0.0377, "HT": 0.2642, "FMT": 0.0377, "GC": 0.0943, "S": 0.5660},
    "MA": {"Q": 0.3592, "HT": 0.0195, "FMT": 0.0032, "GC": 0.1331, "MA": 0.2465,
           "S": 0.3521},
    "S": {"Q": 0.1039, "HT": 0.0195, "FMT": 0.0032, "GC": 0.1331, "MA": 0.1461,
          "S": 0.5942},
})

#: Appendix A (l. 1425): "totally there are 213 transitions from Ar" in the thesis' chains.
AR_TRANSITIONS: Final = 213


class LibraryFigures(NamedTuple):
    """What the thesis prints about its 35 ideal chains (§5.4.1, Fig. 9)."""

    #: l. 1266: "we could correctly predict all the 35 actions with ESECs (100.00%)".
    esec_distinguishable: int = 35
    #: l. 1266: "with SECs we could only predict 25 out of 35 actions (71.43%)".
    sec_distinguishable: int = 25
    #: l. 1266: mean event-based prediction power P_E (eq. 6), ESEC and SEC.
    esec_mean_pe: float = 43.94
    sec_mean_pe: float = 30.94
    #: l. 1257: "maximally eight columns in an ESEC are needed until all actions are
    #: recognized".
    columns_needed: int = 8
    #: l. 1257-1261: "Four actions are found already in column 3, where 18 and 9 ... in
    #: columns 4 and 5 ... The remaining four actions are recognized in column 8."
    unique_per_column: Mapping[int, int] = MappingProxyType({3: 4, 4: 18, 5: 9, 8: 4})
    #: l. 1257: "the most complex action ("pouring") has in total 14 columns".
    max_columns: int = 14
    max_columns_action: str = "pouring"
    n_actions: int = 35


LIBRARY: Final = LibraryFigures()

#: §5.0.6, Table 5.1 (l. 1673-1686): ESEC prediction power on the VR set per action,
#: (average, median).
TABLE_5_1: Final[Mapping[str, tuple[float, float]]] = MappingProxyType({
    "chop": (36.55, 35.78), "cut": (52.11, 51.25), "hide": (36.35, 36.88),
    "uncover": (55.51, 55.86), "put_on_top": (19.61, 21.16), "take_down": (59.31, 58.39),
    "lay": (50.70, 50.57), "push": (61.71, 60.81), "shake": (46.09, 45.71),
    "stir": (55.82, 55.61),
})
#: Table 5.1, row "Total" (l. 1686): average and median over all actions.
TABLE_5_1_TOTAL: Final = (47.38, 50.0)

#: §5.4.2, Fig. 10 (l. 1276 MANIAC, l. 1278 KIT): data set -> method -> (mean frame-based
#: prediction power P_F (eq. 7), share of actions predicted correctly).
PREDICTION: Final[Mapping[str, Mapping[str, tuple[float, float]]]] = MappingProxyType({
    "MANIAC": {"esec": (62.69, 92.8), "sec": (32.11, 80.8), "hmm": (34.48, 70.2)},
    "KIT": {"esec": (61.2, 99.0), "sec": (39.82, 82.33), "hmm": (30.32, 90.33)},
})

#: §5.3, Fig. 8 (l. 1235): MANIAC classification accuracy, method -> (noisy tables,
#: noise-reduced tables).
CLASSIFICATION: Final[Mapping[str, tuple[float, float]]] = MappingProxyType({
    "esec": (86.0, 91.62), "sec": (76.75, 78.25),
})

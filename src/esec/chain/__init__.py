"""The ESEC and SEC matrices (thesis §4.2-4.3): the value type and its JSON and table forms
(``model``), the temporal filters (``filters``), the streaming assembly (``stream``) and the
batch path built from it (``batch``)."""

from esec.chain.batch import (
    Extraction,
    chain_from_recording,
    esec_from_relations,
    extraction_from_recording,
)
from esec.chain.filters import (
    EventGrouper,
    HoldFilter,
    event_columns,
    hold_filter,
    hold_filter_pairs,
)
from esec.chain.model import (
    ASPECT_PREFIX,
    N_PAIRS,
    N_ROWS,
    PAIRS,
    ROLE_SYMBOLS,
    ROW_LABELS,
    Chain,
    Opening,
    chain_from_json,
    dedupe_columns,
    row_index,
    sec_from_chain,
)
from esec.chain.stream import ChainBuilder, ChainCore, Column

__all__ = [
    "ASPECT_PREFIX",
    "N_PAIRS",
    "N_ROWS",
    "PAIRS",
    "ROLE_SYMBOLS",
    "ROW_LABELS",
    "Chain",
    "ChainBuilder",
    "ChainCore",
    "Column",
    "EventGrouper",
    "Extraction",
    "HoldFilter",
    "Opening",
    "chain_from_json",
    "chain_from_recording",
    "dedupe_columns",
    "esec_from_relations",
    "event_columns",
    "extraction_from_recording",
    "hold_filter",
    "hold_filter_pairs",
    "row_index",
    "sec_from_chain",
]

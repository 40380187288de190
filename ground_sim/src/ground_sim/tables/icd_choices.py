"""The number of choices of every ICD value table, as a C header next to the cantools codec.

cantools writes one ``GNC_ICD_<FRAME>_<SIGNAL>_<NAME>_CHOICE`` macro per ``VAL_`` entry but nothing that
says how many there are, so C cannot notice a value added to the ICD. This header adds, per signal with
choices, ``GNC_ICD_<FRAME>_<SIGNAL>_CHOICE_COUNT``; ``flight_sw/src/io/icd_checks.c`` compares each flight
enum with both (every enumerator's value, and the count). Regenerate with ``ground-sim tables generate``
after editing the DBC (and the codec with ``cantools generate_c_source``); the drift test fails otherwise.
"""

from __future__ import annotations

from pathlib import Path

import cantools

from ground_sim.tables.cgen import canonical_inputs, digest, emit_header

CHOICES_PATH = "icd/c/gnc_icd_choices.h"
#: cantools' prefix: the DBC file's stem, as in the codec it generates from the same file.
CODEC_PREFIX = "GNC_ICD"


def value_tables(dbc: Path) -> list[tuple[str, str, dict[int, str]]]:
    """(frame, signal, {value: name}) for every signal with a value table, in DBC order."""
    db = cantools.database.load_file(str(dbc))
    tables = []
    for msg in db.messages:
        for sig in msg.signals:
            if sig.choices:
                tables.append((msg.name, sig.name, {int(k): str(v) for k, v in sig.choices.items()}))
    return tables


def choices_header(dbc: Path, label: str) -> str:
    """The header text for the value tables of ``dbc`` (``label``: how the provenance names the file)."""
    tables = value_tables(dbc)
    lines = []
    for frame, signal, choices in tables:
        values = ", ".join(f"{v} {n}" for v, n in sorted(choices.items()))
        lines.append(f"/* {frame}.{signal}: {values} */")
        lines.append(f"#define {CODEC_PREFIX}_{frame.upper()}_{signal.upper()}_CHOICE_COUNT {len(choices)}u")
    data = "\n".join(lines) + "\n"
    inputs = {"dbc": label, "value_tables_sha256": digest(canonical_inputs(
        {f"{f}.{s}": {str(v): n for v, n in c.items()} for f, s, c in tables}))}
    return emit_header(title="Number of choices of each ICD value table (VAL_ lines of the DBC).",
                       guard="GNC_ICD_CHOICES_H", provenance_macro="GNC_ICD_CHOICES_PROVENANCE",
                       generator="ground_sim.tables", inputs=inputs, data_text=data,
                       regenerate_hint="ground-sim tables generate",
                       doc="The values themselves are the cantools codec's _CHOICE macros (gnc_icd.h);\n"
                           "flight_sw/src/io/icd_checks.c checks the flight enums against both.")

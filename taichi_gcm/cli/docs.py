"""The README's table of run settings, generated from their record (labtests.settings).

    python -m taichi_gcm.cli.docs            # rewrite the table in README.md
    python -m taichi_gcm.cli.docs --check    # exit 1 where README.md's table is not the record's

The table sits between ``BEGIN`` and ``END`` in README.md; tests/test_settings.py checks that
the committed README holds the generated one.
"""
from __future__ import annotations

import sys
from pathlib import Path

BEGIN, END = "<!-- settings:begin -->", "<!-- settings:end -->"
README = Path(__file__).resolve().parents[2] / "README.md"
NOTE = ("<!-- generated from taichi_gcm/labtests/settings.py by `python -m taichi_gcm.cli.docs`; "
        "edit the record, not this table -->")


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def settings_table(table=None) -> str:
    """The Markdown table: one row per setting, its keyword and flag, unit, default, tests,
    whether it changes a run's bits, what it does and why the default."""
    from taichi_gcm.labtests import settings as run_settings
    rows = ["| setting (`run_test` keyword) | flag of `taichi-gcm run` | unit | default | tests | changes the "
            "result | what; why the default |", "|---|---|---|---|---|---|---|"]
    for s in run_settings.settings(table=table):
        default = s.default_words()
        if s.api_default != run_settings.SAME:
            default += f" (`run_test`: {s.default_words(api=True)})"
        rows.append("| " + " | ".join(_cell(c) for c in (
            f"`{s.name}`", f"`{s.flag}`" + (" (also `resume`)" if s.resume else ""), s.unit or "-", default,
            "all" if s.tests is None else ", ".join(s.tests), "yes" if s.bits else "no (speed or outputs only)",
            f"{s.help}; {s.why}")) + " |")
    return "\n".join(rows)


def with_table(text: str, table=None) -> str:
    """``text`` (the README) with the generated table between BEGIN and END."""
    if BEGIN not in text or END not in text:
        raise ValueError(f"the README has no {BEGIN} ... {END} block")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{NOTE}\n\n{settings_table(table)}\n{END}{tail}"


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    text = README.read_text()
    new = with_table(text)
    if "--check" in argv:
        if new != text:
            print(f"{README}: the settings table is not the record's; run python -m taichi_gcm.cli.docs",
                  file=sys.stderr)
            return 1
        return 0
    if new != text:
        README.write_text(new)
        print(f"wrote the settings table into {README}")
    return 0


if __name__ == "__main__":                                   # pragma: no cover
    sys.exit(main())

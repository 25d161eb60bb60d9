#!/usr/bin/env python
"""Write the shipped blank data-entry workbooks into templates/ (one per experiment kind with a schema).

    python scripts/write_templates.py
"""
from pathlib import Path

from labreduce import kinds
from labreduce.readers.template import write_template

OUT = Path(__file__).resolve().parents[1] / "templates"


def main():
    OUT.mkdir(exist_ok=True)
    for k in kinds.discover().values():
        if k.schema is not None:
            p = write_template(OUT / f"{k.name}_template.xlsx", k.schema)
            print(f"wrote {p}")


if __name__ == "__main__":
    main()

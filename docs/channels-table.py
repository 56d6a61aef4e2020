#!/usr/bin/env python3
"""The per-channel re-judging table of docs/studies.md from study folders (study.json).

Usage: python3 docs/channels-table.py FOLDER...  (as docs/channels-campaign.sh writes them)

One row per distinct attractor of each study: the paper's class (the study's `attractor`
label), the strict class (every output channel's error under 0.30), the starts that reach
it, and against its nearest target E_1 and E_2 at the best shift of their mean and each
output channel's range against the target's (min-max over the loops that reach it).
"""
import json
import sys
from pathlib import Path

CLASS_NAMES = {"a": "A", "b": "B", "fixed_point": "fixed point", "periodic": "periodic", "other": "other"}


def start(initial):
    kind = initial.get("kind")
    if kind == "rest":
        return f"face {initial['face']}"
    if kind == "trained":
        return f"s_{str(initial['target']).upper()}^I"
    if kind == "segment":
        return f"segment {initial['index']}"
    return kind or "?"


def judged(result):
    """(strict class, [E_1, E_2], [(y range, d range)] x 2) against the nearest target."""
    among = result.get("among")
    if among:
        c = among["classification"]
        names = among["names"]
        errors = c["errors"]
        strict = c.get("strict_class")
        strict_name = None
        if strict is not None:
            strict_name = names[strict["index"]] if strict["class"] == "target" else CLASS_NAMES[strict["class"]]
        k = c["class"]["index"] if c["class"]["class"] == "target" else min(
            range(len(errors)), key=lambda i: errors[i]["error"])
        return strict_name, errors[k], names[k]
    c = result.get("classification")
    if c is None:
        return None, None, None
    strict = c.get("strict_class")
    k = 0 if c["error_a"]["error"] <= c["error_b"]["error"] else 1
    return CLASS_NAMES.get(strict), [c["error_a"], c["error_b"]][k], "AB"[k]


def span(values, digits):
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    lo, hi = min(values), max(values)
    return f"{lo:.{digits}f}" if f"{lo:.{digits}f}" == f"{hi:.{digits}f}" else f"{lo:.{digits}f}-{hi:.{digits}f}"


def main(folders):
    print("| study | paper class | strict class | from | against | E_1 | E_2 | y1 range / d1 | y2 range / d2 |")
    print("|---|---|---|---|---|---|---|---|---|")
    for folder in folders:
        path = Path(folder) / "study.json"
        if not path.exists():
            continue
        rows = json.loads(path.read_text())
        rows = rows["rows"] if isinstance(rows, dict) else rows
        groups = {}
        for row in rows:
            result = row.get("result")
            if result is None:
                continue
            strict, error, target = judged(result)
            key = (row["attractor"], strict if error else "-", target)
            groups.setdefault(key, []).append((start(result["initial"]), error))
        for (label, strict, target), members in groups.items():
            errors = [e for _, e in members if e]
            channels = [e.get("channels") for e in errors]
            cells = [Path(folder).name, label, strict or "-", ", ".join(s for s, _ in members), target or "-"]
            cells.append(span([e["per_channel"][0] for e in errors], 3))
            cells.append(span([e["per_channel"][1] for e in errors], 3))
            for i in range(2):
                y = span([c[i]["output_range"] for c in channels if c], 3)
                d = span([c[i]["target_range"] for c in channels if c], 3)
                cells.append(f"{y} / {d}")
            print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])

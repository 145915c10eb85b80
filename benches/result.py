"""One benchmark result as the JSON file docs/benchmarks.md is generated from.

    python3 benches/result.py NAME TITLE COMMAND NOTE < table.tsv

reads a tab-separated table (first line: the column names) on standard input
and writes benches/results/NAME.json with the machine, the UTC date and the
command that produced it. Scripts in benches/ call it after a run; rerun the
script to refresh a figure, then `python3 benches/report.py`.
"""

import datetime
import json
import os
import platform
import sys


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def main():
    name, title, command, note = sys.argv[1:5]
    lines = [l.rstrip("\n") for l in sys.stdin if l.strip()]
    columns = lines[0].split("\t")
    rows = [l.split("\t") for l in lines[1:]]
    if any(len(r) != len(columns) for r in rows):
        sys.exit(f"result.py: a row of {name} does not have {len(columns)} cells")
    result = {
        "name": name,
        "title": title,
        "machine": machine(),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "command": command,
        "columns": columns,
        "rows": rows,
        "note": note,
    }
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "results", f"{name}.json")
    with open(path, "w") as f:
        json.dump(result, f, indent=2)
        f.write("\n")
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()

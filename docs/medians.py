"""Median of each column of a rounds file (one line a round, numbers separated by spaces) and
the ratio of the second column to the first; used by the timing scripts in docs/."""
import statistics
import sys

rows = [tuple(map(float, line.split())) for line in open(sys.argv[1])]
first, second = (statistics.median(r[k] for r in rows) for k in (0, 1))
widths = [int(w) for w in sys.argv[2].split(",")]
digits = int(sys.argv[3]) if len(sys.argv) > 3 else 0
print(f"median  {first:{widths[0]}.{digits}f}  {second:{widths[1]}.{digits}f}  {second / first:5.2f}")

"""What the study's scoring scripts share: their command line and the speed classes."""
import argparse
import csv


def study_arguments(doc):
    """Parses --manifest --truth --method NAME=DIR... --journeys J... --csv -o; returns the
    arguments, each journey's speed class and the classes fastest first."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--manifest", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--method", action="append", required=True, metavar="NAME=DIR")
    ap.add_argument("--journeys", nargs="+", required=True)
    ap.add_argument("--csv", required=True)
    ap.add_argument("-o", required=True)
    args = ap.parse_args()
    with open(args.manifest) as f:
        speed = {r["journey"]: r["speed_class"] for r in csv.DictReader(f)}
    classes = sorted({speed[j] for j in args.journeys}, key=lambda c: -float(c))
    return args, speed, classes

#!/usr/bin/env python3
# Summarises the detectability study of the training draws (the CSV that
# `cargo test --release --bin weldcheck detectability_of_the_draws -- --ignored` writes, see
# src/commands/generate/detectability.rs): per group of defective records, the known-signal
# detectability d' (quantiles), the Neyman-Pearson bound on the share any detector finds at a
# 1 % false-alarm rate, and what the shipped detector said (right, called smooth).
# usage: detectability.py [FILE.csv]   (default /tmp/detectability.csv)
import csv, math, sys
from statistics import NormalDist

path = sys.argv[1] if len(sys.argv) > 1 else "/tmp/detectability.csv"
rows = [r for r in csv.DictReader(open(path)) if r["label"] != "smooth"]
Z = NormalDist().inv_cdf(0.99)


def q(values, f):
    v = sorted(values)
    return v[int(f * (len(v) - 1))]


def line(name, group):
    if not group:
        return
    d = [float(r["d"]) for r in group]
    bound = sum(NormalDist().cdf(x - Z) if math.isfinite(x) else 1.0 for x in d) / len(d)
    right = sum(r["detected"] == r["label"] for r in group) / len(group)
    smooth = sum(r["detected"] == "smooth" for r in group) / len(group)
    qs = " ".join("%7.1f" % q(d, f) for f in (0.01, 0.05, 0.1, 0.5))
    print("%-34s %5d  %s   %6.2f %%   %5.1f %%  %5.1f %%" % (name, len(group), qs, 100 * bound, 100 * right, 100 * smooth))


print("%-34s %5s  %7s %7s %7s %7s   %8s   %7s %7s" % ("defective records", "n", "d' 1%", "5%", "10%", "50%", "bound", "right", "smooth"))
line("all", rows)
line("rough (roughness and noise)", [r for r in rows if r["clean"] == "false"])
line("clean", [r for r in rows if r["clean"] == "true"])
line("one channel", [r for r in rows if r["channels"] != "both"])
line("triggered clips", [r for r in rows if float(r["clip_ms"]) > 0])
line("weakest rail 0.05-0.1 mm", [r for r in rows if float(r["min_delta_mm"]) < 0.1])
line("slope under 0.5 mm/m", [r for r in rows if float(r["slope_mm_per_m"]) < 0.5])
line("the detector wrong", [r for r in rows if r["detected"] != r["label"]])
line("the detector called smooth", [r for r in rows if r["detected"] == "smooth"])
for key, name in (("d_2k", "below 2 kHz"), ("d_500", "below 500 Hz")):
    d = [float(r[key]) for r in rows]
    print("d' %-31s %5d  %s" % (name, len(d), " ".join("%7.1f" % q(d, f) for f in (0.01, 0.05, 0.1, 0.5))))

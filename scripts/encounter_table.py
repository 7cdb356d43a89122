#!/usr/bin/env python3
"""Runs the shipped encounter benchmark (scenarios/encounter-*.toml) under each planner
rule with `skyform run` and prints the per-rule table of docs/encounters.md.
Usage: python3 scripts/encounter_table.py [SKYFORM] [OUT]"""
import glob, json, os, subprocess, sys

exe = sys.argv[1] if len(sys.argv) > 1 else "target/release/skyform"
out = sys.argv[2] if len(sys.argv) > 2 else "out/encounters"
RULES = [
    ("paper", ["planner.virtual_force.rule=\"paper\""]),
    ("head-on", ["planner.virtual_force.rule=\"head-on\""]),
    ("detour", ["planner.virtual_force.rule=\"detour\""]),
    ("detour + limit 5 m", ["planner.virtual_force.rule=\"detour\"", "planner.attraction_limit=5.0"]),
    ("cbf (Wang et al. 2017)", ["planner.virtual_force.rule=\"cbf\""]),
    ("keep-right, no limit", ["planner.virtual_force.rule=\"keep-right\"", "planner.attraction_limit=1e9"]),
    ("keep-right, gate always", ["planner.virtual_force.rule=\"keep-right\"", "planner.virtual_force.gate=\"always\"", "planner.attraction_limit=5.0"]),
    ("keep-right + limit 5 m", ["planner.virtual_force.rule=\"keep-right\"", "planner.attraction_limit=5.0"]),
    ("keep-right, obstacle slide as detour", ["planner.virtual_force.rule=\"keep-right\"", "planner.virtual_force.obstacle=\"detour\""]),
]
files = sorted(glob.glob("scenarios/encounter-*.toml"))
print("| rule | runs | deadlock runs | capture runs | violation runs | min separation (m) | mean delay per encounter (s) | max delay (s) | path overhead (%) |")
print("|---|---|---|---|---|---|---|---|---|")
for label, sets in RULES:
    runs = dead = cap = viol = 0
    seps, delays, over = [], [], []
    failures = []
    for f in files:
        stem = os.path.basename(f)[:-5]
        d = os.path.join(out, label.replace(" ", "_").replace("(", "").replace(")", "").replace(".", ""), stem)
        args = [exe, "run", f, "--out", d, "--force", "--quiet"]
        for s in sets:
            args += ["--set", s]
        subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for sj in sorted(glob.glob(os.path.join(d, "**", "summary.json"), recursive=True)):
            s = json.load(open(sj))
            runs += 1
            ag = [a["formation"] for a in s["agents"]]
            name = stem + "/" + os.path.basename(os.path.dirname(sj))
            if s["status"] != "completed":
                failures.append(name + " diverged")
                dead += 1
                continue
            dl = any(a["stuck"] for a in ag)
            cp = any(a["captured"] for a in ag)
            vi = any(a["separation_violation"] for a in ag)
            dead += dl; cap += cp; viol += vi
            if dl or cp or vi:
                failures.append(name + ":" + (" deadlock" if dl else "") + (" capture" if cp else "") + (" violation" if vi else ""))
            m = [a["min_agent_distance"] for a in ag if a["min_agent_distance"] is not None]
            if m:
                seps.append(min(m))
            delays += [d for e in s["encounters"] for d in e["delay"]]
            pl = sum(a["path_length"] for a in ag); rl = sum(a["reference_length"] for a in ag)
            over.append(pl / rl - 1)
    print(f"| {label} | {runs} | {dead} | {cap} | {viol} | {min(seps):.3g} | {sum(delays)/max(len(delays),1):.3g} | {max(delays, default=0):.3g} | {100*sum(over)/len(over):.3g} |")
    if failures:
        print("  fails:", "; ".join(failures), file=sys.stderr)

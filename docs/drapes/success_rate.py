#!/usr/bin/env python3
"""Success rate of the drapes of a garmentgen dataset, by garment type and body, from the runner's
ledger journals (rows of finished samples) and `garmentgen show patterns`.
Success (GarmentCodeData's QC): static equilibrium, body_intersections <= 35, self_intersections <= 300.
Environment: LINES=a:b reads only lines a..b of the drapes journal (one run of the stage among several;
SKIP_LINES=a is LINES=a:), DESIGNS=n only the first n designs (to compare runs on the same designs)."""
import json, subprocess, sys, collections, os

root = sys.argv[1]            # dataset root
config = sys.argv[2]          # pipeline.toml
gg = sys.argv[3] if len(sys.argv) > 3 else "garmentgen"

def journal(stage):
    done, failed = {}, {}
    path = os.path.join(root, ".garmentgen/ledger", f"{stage}.journal.jsonl")
    lines = os.environ.get("LINES", os.environ.get("SKIP_LINES", "0") + ":") if stage == "drapes" else "0:"
    first, last = lines.split(":")
    first, last = int(first or 0), int(last) if last else None
    designs = int(os.environ["DESIGNS"]) if "DESIGNS" in os.environ else None
    for n_line, line in enumerate(open(path)):
        if n_line < first or (last is not None and n_line >= last):
            continue
        e = json.loads(line)
        sid = e.get("sample_id") or e.get("entry", {}).get("sample_id", "")
        if designs is not None and sid.startswith("design_") and int(sid.split("_")[1]) >= designs:
            continue
        if e.get("event") == "start":
            # a newer run of the sample (other code or parameters) replaces the older result
            for d in (done, failed):
                if e["sample_id"] in d and d[e["sample_id"]]["fingerprint"] != e["fingerprint"]:
                    del d[e["sample_id"]]
        if e.get("event") == "done":
            en = e["entry"]
            if en["status"] == "ok":
                done[en["sample_id"]] = en
                failed.pop(en["sample_id"], None)
            else:
                failed[en["sample_id"]] = en
    return done, failed

drapes, drape_failed = journal("drapes")
# box meshes that failed, from `garmentgen status` (the meshes ledger may be compacted to Parquet)
mesh_failed, stage = {}, None
status = subprocess.run([gg, "--config", config, "status"], capture_output=True, text=True).stdout
for line in status.splitlines():
    if not line.startswith(" "):
        stage = line.split(":")[0]
    elif stage == "meshes" and line.strip().startswith("failed "):
        sid, _, reason = line.strip()[len("failed "):].partition(": ")
        mesh_failed[sid] = {"reason": reason}
reached = {sid.rsplit("_", 1)[0] for sid in list(drapes) + list(drape_failed)}
if reached:
    # a partial run: box meshes of designs that it did not reach do not count
    last = max(int(d.split("_")[1]) for d in reached)
    mesh_failed = {k: v for k, v in mesh_failed.items() if int(k.split("_")[1]) <= last}
out = subprocess.run([gg, "--config", config, "show", "patterns", "--columns",
                      "sample_id,garment_type,upper,bottom"], capture_output=True, text=True).stdout
types = {}
for line in out.splitlines():
    cells = [c.strip() for c in line.strip("│").split("┆")]
    if len(cells) == 4 and cells[0].startswith("design_"):
        types[cells[0]] = (cells[1], cells[2], cells[3])

rows = []
for sid, en in sorted(drapes.items()):
    r = en["row"]
    design, body = sid.rsplit("_", 1)
    fails = []
    if r["status"] != "static":
        fails.append("not static")
    if r["body_intersections"] > 35:
        fails.append("body > 35")
    if r["self_intersections"] > 300:
        fails.append("self > 300")
    rows.append((sid, design, body, types.get(design, ("?", "?", "?")), r, fails, en["duration_s"]))

def table(key):
    agg = collections.OrderedDict()
    for row in rows:
        k = key(row)
        a = agg.setdefault(k, [0, 0, collections.Counter()])
        a[0] += 1
        a[1] += not row[5]
        for f in row[5]:
            a[2][f] += 1
    return agg

print(f"drapes finished: {len(rows)} ({len(set(r[1] for r in rows))} designs); drape failures (crash, timeout): {len(drape_failed)}")
for name, key in [("garment type", lambda r: r[3][0]), ("body", lambda r: r[2]),
                  ("garment type and body", lambda r: (r[3][0], r[2]))]:
    print(f"\n| {name} | drapes | success | rate | not static | body > 35 | self > 300 |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    agg = table(key)
    for k in sorted(agg, key=str):
        n, ok, c = agg[k]
        print(f"| {k if isinstance(k, str) else ' / '.join(k)} | {n} | {ok} | {100 * ok / n:.1f} % | {c['not static']} | {c['body > 35']} | {c['self > 300']} |")
    n = sum(a[0] for a in agg.values()); ok = sum(a[1] for a in agg.values())
    print(f"| all | {n} | {ok} | {100 * ok / max(n, 1):.1f} % | | | |")
n_all = len(rows) + len(drape_failed)
ok_all = sum(not r[5] for r in rows)
print(f"\nwith the failed drapes (time limit, crash) counted as failures: {ok_all} of {n_all}, {100 * ok_all / max(n_all, 1):.1f} %")
n_pts = n_all + len(mesh_failed)
print(f"with the box meshes that failed too (every data point the patterns stage made): {ok_all} of {n_pts}, {100 * ok_all / max(n_pts, 1):.1f} %")
times = sorted(r[6] for r in rows)
if times:
    print(f"\nwall time per drape (one thread each, 2 workers): median {times[len(times)//2]:.1f} s, mean {sum(times)/len(times):.1f} s, max {times[-1]:.0f} s")
print("\nfailures:")
for row in rows:
    if row[5]:
        r = row[4]
        print(f"{row[0]}\t{row[3][0]}\t{row[3][1]}/{row[3][2]}\t{r['material']}\t{r['frames']} frames\tbody {r['body_intersections']}\tself {r['self_intersections']}\t{', '.join(row[5])}")
for sid, en in drape_failed.items():
    print(f"{sid}\tFAILED\t{en.get('reason')}")
for sid, en in sorted(mesh_failed.items()):
    print(f"{sid}\tBOX MESH FAILED\t{en.get('reason')}")

#!/usr/bin/env python3
"""Writes the fixed garment set of `garmentgen bench garments` (data/bench/garments/) from a
dataset made by the pipeline up to the meshes stage.

Each garment is stored small: its fitted sewing pattern (GarmentCode's specification JSON, cm),
the body it was fitted to (the mean body, or a body of the model by its shape coefficients and arm
offset), the material the drapes stage draws for it, and the box mesh's vertex and face counts
(the benchmark checks that the box mesh it rebuilds has them). So the set does not change when the
design sampler, the garment programs or the measurements change; only the box mesher, the body
model and the solver are measured.

The set used (2026-12-18): the 300-design study (dataset.size = 300, dataset.seed = 1, the
default pipeline.toml otherwise) run up to `meshes`:

    python3 tools/bench_garments/make_set.py <dataset> data/bench/garments

needs: pip install polars blake3
"""
import json, os, random, sys

import blake3
import polars as pl

# the known hard cases of the study (README of drapes-11, issue notes), by sample id
HARD = {
    "design_00002_mean": "long sleeves through the bodice at the start (about 2000 crossing edges)",
    "design_00005_mean": "hoodie over a fitted waistband",
    "design_00062_mean": "gathered waist, long skirt (self-intersection failure)",
    "design_00078_mean": "shirt gathered into a waistband",
    "design_00082_mean": "gathered waist (self-intersection failure)",
    "design_00089_mean": "jumpsuit: the retry that differed between the pipeline and the redrape example",
    "design_00107_mean": "jumpsuit that needed the second attempt",
    "design_00113_mean": "tiered top (layered panels)",
    "design_00123_random": "skirt that fell to the floor on its random body",
    "design_00156_random": "tiered skirt crumpled under the top (64k vertices)",
    "design_00165_mean": "circle skirt under a fitted top (1214 crossing edges)",
    "design_00173_random": "skirt too loose for a heavy body, falling off",
    "design_00201_mean": "floor-length full skirt piled on the feet (68k vertices)",
    "design_00225_mean": "drop-crotch trousers",
    "design_00237_random": "dress tangled at the start (2427 crossing edges)",
    "design_00245_mean": "short flared hem between the thighs",
    "design_00246_mean": "long dress, 453 s with its retry",
    "design_00266_random": "tiered skirt sliding",
    "design_00273_mean": "jumpsuit: hems through the feet, collar through the shoulder",
    "design_00212_mean": "floor-length godet skirt",
    "design_00236_random": "long asymmetric circle skirt",
    "design_00008_mean": "floor-length tiered skirt under a fitted top",
    "design_00141_random": "long tiered skirt under a fitted top",
}
# typical garments, drawn at random per garment type in proportion to the study
TYPICAL = {"dress": 6, "upper_garment": 4, "skirt": 4, "jumpsuit": 1, "pants": 2}
MATERIALS = ["soft", "mid_bending", "minimal_bending"]


def sample_seed(master, stage, sample):
    h = blake3.blake3(b"garmentgen sample seed v1\0" + master.to_bytes(8, "little")
                      + stage.encode() + b"\0" + sample.encode()).digest()
    return int.from_bytes(h[:8], "little") >> 1


def main(dataset, out):
    designs = pl.read_parquet(f"{dataset}/patterns/designs.parquet")
    bodies = {r["sample_id"]: r for r in pl.read_parquet(f"{dataset}/bodies/bodies.parquet").to_dicts()}
    meshes = {r["sample_id"]: r for r in pl.read_parquet(f"{dataset}/meshes/meshes.parquet").to_dicts()}
    types = {r["sample_id"]: r for r in designs.to_dicts()}
    rng = random.Random(21)
    picked = dict(HARD)
    for t, n in TYPICAL.items():
        pool = sorted(s for s in meshes if types[s.rsplit("_", 1)[0]]["garment_type"] == t and s not in picked)
        for s in rng.sample(pool, n):
            picked[s] = f"typical {t.replace('_', ' ')}, drawn at random (seed 21)"
    os.makedirs(out, exist_ok=True)
    for sample, why in sorted(picked.items()):
        design, tag = sample.rsplit("_", 1)
        d = types[design]
        body_id = "mean" if tag == "mean" else d["random_body"]
        b = bodies[body_id]
        body = {"id": "mean"} if body_id == "mean" else {
            "id": body_id, "coefficients": b["shape_coefficients"], "arm_offset_deg": b["arm_offset_deg"]}
        spec = json.load(open(f"{dataset}/meshes/{sample}/specification.json"))
        m = meshes[sample]
        entry = {
            "name": sample,
            "why": why,
            "garment_type": d["garment_type"],
            "classes": {"upper": d["upper"], "waistband": d["waistband"], "bottom": d["bottom"]},
            "source": "study of 300 designs, dataset.seed 1, patterns-4",
            "material": MATERIALS[sample_seed(1, "drapes", sample) % 3],
            "body": body,
            "box_mesh": {"vertices": m["vertices"], "faces": m["faces"]},
            "specification": spec,
        }
        with open(f"{out}/{sample}.json", "w") as f:
            json.dump(entry, f, separators=(",", ":"))
            f.write("\n")
    print(f"{len(picked)} garments written to {out}")


if __name__ == "__main__":
    main(*sys.argv[1:3])

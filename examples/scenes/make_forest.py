#!/usr/bin/env python3
"""Writes forest.toml: 1000 copies of the default tree on a jittered grid, each turned about
Y and scaled by a random amount (fixed seed, so the file is always the same).
    python3 examples/scenes/make_forest.py > examples/scenes/forest.toml"""
import random

random.seed(1)
SPACING = 5.5   # metres between grid points
SIDE = 32       # 32 x 32 points, the first 1000 kept
print("""# A forest: 1000 copies of the default tree, one plant built once and placed 1000 times
# through Embree instancing, so memory grows with the one plant, not the copies. Written by
# make_forest.py (a jittered 32 x 32 grid, 5.5 m apart, random turn and scale, fixed seed).
# The benchmark scene of issue 4 section 6 (1000 instances at the resolution and samples of
# one tree).
#   sylva render examples/scenes/forest.toml -o forest.png

# An array of inline tables is the same as one [[instance]] table per copy. It comes before
# the first [table] header: a key after a header belongs to that table.
instance = [""")
half = (SIDE - 1) * SPACING / 2
for i in range(1000):
    gx, gz = i % SIDE, i // SIDE
    x = gx * SPACING - half + random.uniform(-1.8, 1.8)
    z = gz * SPACING - half + random.uniform(-1.8, 1.8)
    turn = random.uniform(0, 360)
    scale = random.uniform(0.75, 1.25)
    print(f"  {{ translation = [{x:.2f}, 0, {z:.2f}], rotation = [0, {turn:.1f}, 0], "
          f"scale = {scale:.3f} }},")
print("""]

[camera]
view = "three-quarter"
margin = 0.02

[sun]
azimuth = -30
elevation = 40

[render]
size = [1280, 720]
spp = 16""")

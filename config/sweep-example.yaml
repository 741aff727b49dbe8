# Example sweep: how do the axis errors change with window length, marker noise, RoM and the alignment mode?
#   build/imualign sweep config/sweep-example.yaml --out sweep-example --jobs 2
# Format and every parameter: docs/sweeps.md (or `build/imualign sweep --list-parameters`).
format: imualign-sweep/1
preset: paper          # base phantom preset: paper | hinge | offset
seed: 2021             # sweep seed; unit seeds derive from it, the cell and the replicate
replicates: 5          # phantom studies (specimens) per cell
grid:                  # crossed; the last key varies fastest
  windows.length: [250, 500]
  noise.marker_noise_m: [0.0001, 0.0003, 0.001]
  rom_deg: [60, 110]   # replaces the design's RoM levels: each cell has 9 trials (3 planes x 3 excitations)
  alignment: [pooled, per_trial]
random:                # optional: `count` draws, crossed with the grid
  count: 2
  params:
    knee.femur_frontal_offset_deg: {uniform: [-4, 4]}

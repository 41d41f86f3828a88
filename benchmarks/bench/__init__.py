"""The `make bench` scripts (speed and memory goals live here, never in unit tests), one
module each, run as `python -m benchmarks.bench.<name>`: `formulations` (the reference's
rays/s per formulation), `fast_configs` (each fast-path configuration's table build and
frame), `shift` (the frequency shift's cost, paired), `disk` (the disk's frame against its
sky, paired), `pixel_truth` (the pixel truth's error bar's coverage), `xla_costs` (XLA CPU's
unit costs) and `gpu` (`make bench-gpu`: needs only what a GPU machine has). Each writes
JSON under --out (reports/out/bench/ by default)."""

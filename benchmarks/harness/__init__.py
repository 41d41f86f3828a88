"""The machinery the harness commands share (private: the public API is `benchmarks` and
`benchmarks.renderers`): the store of results and the per-frame comparison (`_core`), the
per-pixel metrics (`_metrics`), the truth of a pixel's landing (`_truth`), the scene catalogue
(`_catalogue`), the catalogue comparison (`_compare`), the shared command-line flags (`_args`),
the one writer of a command's JSON + CSV (`_output`), and the timing and memory helpers
(`_timing`, `_memory`). It imports the interface (`benchmarks.renderers`) and nothing of the
commands (`benchmarks.commands`) or of the `make bench` scripts (`benchmarks.bench`)."""

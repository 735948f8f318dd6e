"""The benchmarks of `pbd-grasp bench <what>`: one module each with `add_arguments(parser)` and
`run(args) -> dict` (printed as one JSON object with --json). May import every layer up to graph/, never
experiments/ or cli/; heavy libraries inside `run` so the CLI's help stays light."""

"""The benchmark suite of longrunout (bench/README.md): config -> runs -> summaries -> docs."""

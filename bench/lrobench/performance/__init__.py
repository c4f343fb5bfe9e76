"""Performance studies: cost, run time against error, stability, ranks, default run, theory speed."""

"""Tools built on the solver and the branch studies: ``sweep`` (resumable solves
along r0), ``limit_checks`` (the expansions against the numerics, fitted
slopes, Richardson constants) and ``bench`` (error against run time beside
the peers; the stability report)."""

"""Scripts that derive, verify and write: ``python -m derivations.<name> --out DIR``
(LaTeX, Tables I-IV, the figures, the whole reproduction, the generated modules)."""

"""The expansions: SymPy derivations of the limits (symbolic modules) and the numbers
made from them (``predict``, ``_generated_asymptotic``), and the inputs' statement
(``inputs``).  Imports nothing of ``numerics`` or ``derivations``."""

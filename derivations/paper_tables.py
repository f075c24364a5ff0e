"""The paper's Tables I-IV as printed and as laid out: the printed (rounded) values, typed
in for the comparison file only (never used as a result), the c_s of each column, the
rows and captions, and why a cell can differ from the print.  Read by
``derivations.tables``."""

from __future__ import annotations

PAPER_NOTE = ("The paper's printed values are typed in below for comparison only; no "
              "computed cell uses them.")
# The paper's printed (rounded) values, for the comparison file only.
PAPER = {
    "table1": {"cs": ["2.75", "2 sqrt2", "3"],
               "r01": ["0.44", "0.49", "0.55"], "r02": ["1.14", "1.15", "1.17"],
               "r03": ["0.36", "0.31", "0.26"], "r04": ["0.74", "0.78", "0.85"]},
    "table2": {"cs": ["-1", "0", "1", "2", "2.7", "2.75", "2 sqrt2", "3"],
               "mu": ["-1.91", "0", "0.91", "0.83", "0.17", "0.11", "0", "-0.26"],
               "energy": ["3.66", "2", "0.84", "0.17", "0.004", "0.0015", "0", "0.0074"],
               "force_over_4pi": ["-3.83", "-2.83", "-1.83", "-0.83", "-0.13", "-0.08", "0",
                                  "0.17"]},
    "table3": {"cs": ["-1", "0", "1", "2", "2.25", "2.4", "2^(4/3)", "2.55"],
               "r0_sc": ["1.68", "1.66", "1.68", "1.74", "1.75", "1.76", "1.77", "1.78"],
               "theta_dot0_sc": ["3.83", "3.62", "3.63", "3.93", "4.04", "4.11", "4.17",
                                 "4.19"],
               "theta_ddot0_sc": ["-4.17", "-2.74", "-2.38", "-3.08", "-3.45", "-3.69",
                                  "-3.91", "-3.96"],
               "p_mc": ["4.44", "0", "-1.91", "-1.3", "-0.76", "-0.36", "0", "0.1"],
               "p_sc": ["-7.25", "-7.56", "-7.75", "-7.7", "-7.69", "-7.67", "-7.66", "-7.64"],
               "ell_p_sc_2_over_pi": ["1.21", "1.20", "1.22", "1.23", "1.24", "1.25", "1.25",
                                      "1.26"],
               "area_sc": ["1.73", "1.71", "1.74", "1.83", "1.84", "1.86", "1.87", "1.88"],
               "energy_mc": ["3.9", "2", "0.73", "0.08", "0.02", "0.004", "0", "0.0003"],
               "energy_sc": ["4.25", "2.4", "1.51", "1.58", "1.74", "1.89", "2.03", "2.06"],
               "force_over_4pi_mc": ["-3.52", "-2.52", "-1.52", "-0.52", "-0.27", "-0.12",
                                     "0", "0.03"],
               "force_over_4pi_sc": ["6.98", "4.56", "4", "5.36", "6.05", "6.52", "6.93",
                                     "7.04"]},
    "table4": {"cs": ["2.4", "2^(4/3)", "2.55"],
               "r01": ["0.46", "0.5", "0.512"], "r02": ["1.89", "1.9", "1.91"],
               "r03": ["0.4", "0.35", "0.34"], "r04": ["1.62", "1.63", "1.64"],
               "r05": ["0.93", "0.86", "0.84"], "r06": ["0.8", "0.86", "0.87"]},
}
CS_VALUES = {
    "table1": ["2.75", "2*sqrt(2)", "3"],
    "table2": ["-1", "0", "1", "2", "2.7", "2.75", "2*sqrt(2)", "3"],
    "table3": ["-1", "0", "1", "2", "2.25", "2.4", "2**(4/3)", "2.55"],
    "table4": ["2.4", "2**(4/3)", "2.55"],
}
QUICK = {"table1": ["3"], "table2": ["0", "3"], "table3": ["0"], "table4": ["2**(4/3)"]}
CS_LATEX = {"2*sqrt(2)": r"$2\sqrt{2}$", "2**(4/3)": r"$2^{4/3}$"}

ROWS = {
    "table1": [("r01", r"$\medbullet$ $r^a_{01}$ (fold, min)"),
               ("r02", r"$\blacksquare$ $r^a_{02}$ (fold, max)"),
               ("r03", r"$\blacktriangle$ $r^a_{03}$ (S-bend fold or $\dot\Theta_0=0$)"),
               ("r04", r"$\bigstar$ $r^a_{04}$ (energy crossing)"),
               ("neck_closes_sphere", r"neck closes, branch from the sphere"),
               ("neck_closes_mc", r"neck closes, branch from $r_0\to0$")],
    "table2": [("mu", r"$\mu^a_{mc}$"), ("energy", r"$h^a_{B\,mc}$"),
               ("force_over_4pi", r"$\frac{1}{4\pi}f^a_{0\,mc}$")],
    "table3": [("r0_sc", r"$r^v_{0\,sc}$"), ("theta_dot0_sc", r"$\dot\Theta^v_{0\,sc}$"),
               ("theta_ddot0_sc", r"$\ddot\Theta^v_{0\,sc}$"), ("p_mc", r"$\mathrm{p}^v_{mc}$"),
               ("p_sc", r"$\mathrm{p}^v_{sc}$"),
               ("ell_p_sc_2_over_pi", r"$\frac{2}{\pi}\ell^v_{p\,sc}$"),
               ("area_sc", r"$a^v_{sc}$"), ("energy_mc", r"$h^v_{B\,mc}$"),
               ("energy_sc", r"$h^v_{B\,sc}$"),
               ("force_over_4pi_mc", r"$\frac{1}{4\pi}f^v_{0\,mc}$"),
               ("force_over_4pi_sc", r"$\frac{1}{4\pi}f^v_{0\,sc}$")],
    "table4": [("r01", r"$\medbullet$ $r^v_{01}$ (fold, min)"),
               ("r02", r"$\blacksquare$ $r^v_{02}$ (central self-contact)"),
               ("r03", r"$\blacktriangle$ $r^v_{03}$ (fold, max)"),
               ("r04", r"$\Diamondblack$ $r^v_{04}$ (small necks in self-contact)"),
               ("r05", r"$-$ $r^v_{05}$ (neck closes)"),
               ("r06", r"$\bigstar$ $r^v_{06}$ (energy crossing)")],
}
CAPTIONS = {
    "table1": "Fixed area: $r_0$ of folds, crossings and closing necks (computed).",
    "table2": "Fixed area, maximum constriction: closed form / numerics at $r_0=10^{-5}$.",
    "table3": "Fixed volume, maximum constriction (closed form / numerics at "
              "$r_0=10^{-5}$) and self-contact (computed).",
    "table4": "Fixed volume: $r_0$ of folds, self-contacts, closing necks and crossings "
              "(computed).",
}
# Why a cell can differ from the paper's print, or cannot be computed.
REASONS = {
    ("table1", "r03"): "the paper gives no criterion; ours: the maximum of r0 of the "
    "S-bend through which the second branch joins the curve to r0 -> 0 (c_s = 2.75), or, "
    "where the S-bend has unfolded (c_s = 3), dotTheta_0 = 0 on that curve (where its neck "
    "merges into the equatorial waist); the paper's 0.26 at c_s = 3 may mark the steep "
    "remnant of the S-bend (f0 drops by 4 between r0 = 0.262 and 0.272)",
    ("table1", "r04"): "where the smooth branches have pinched off (between the two "
    "closing-neck values of the column) the second branch is the family of limit shapes "
    "with a closed neck (numerics.branches.limit_shapes; its events refined at the working "
    "precision): r^a_04 is its energy crossing with the original sequence",
    ("table3", "theta_dot0_sc", "0"): "the paper's self-contact values at c_s = 0 fit no "
    "single r0 on the branch: dotTheta_0 = 3.62 would need r0 ~ 1.63, p = -7.56 r0 ~ 1.665, "
    "(2/pi) l_p = 1.20 r0 ~ 1.654 (measured with `solve` at r0 = 1.64..1.662), while r0_sc, "
    "a, h_B and f0 agree with ours; ours pass the residual checks (H, volume, the two "
    "force expressions) and z(l_p) = 0 to the working precision",
    ("table3", "theta_ddot0_sc", "2"): "the paper's c_s = 2 self-contact column (ddotTheta_0 "
    "= -3.08, a = 1.83, h_B = 1.58, f0/4pi = 5.36) matches our shapes at r0 ~ 1.741 "
    "(measured with `solve` at r0 = 1.70..1.7355), just past the contact we find at "
    "1.73559 (z(l_p) = 0 to the working precision): there the poles have crossed; the "
    "printed r0 = 1.74 is consistent with both",
    ("table4", "r04"): "on the family of limit shapes with a closed neck (past r^v_05; "
    "numerics.branches.limit_shapes, refined at the working precision): where the central "
    "pole reaches the equatorial plane and the two necks touch",
    ("table4", "r06"): "the energy crossing of the limit-shape family (past r^v_05; "
    "numerics.branches.limit_shapes, refined at the working precision) with the original "
    "sequence",
}


for _k in ("p_sc", "ell_p_sc_2_over_pi"):
    REASONS[("table3", _k, "0")] = REASONS[("table3", "theta_dot0_sc", "0")]
for _k in ("area_sc", "energy_sc", "force_over_4pi_sc"):
    REASONS[("table3", _k, "2")] = REASONS[("table3", "theta_ddot0_sc", "2")]

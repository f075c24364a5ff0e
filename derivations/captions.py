"""The paper's figure and table captions, quoted from its LaTeX source (for the
reproduction index, which shows each computed figure and table beside them).

Text only: no number or formula here is used in a computation.
"""

CAPTIONS = {
    'fig:1': (
        '(a)-(e) Sequence of constricted vesicles with fixed area and $C_s=0$. (e) At the '
        'maximum constriction, the vesicle consists of two quasispherical surfaces '
        'connected by a small catenoid-like neck. (f) Magnification of the small neck. '
        'The bending energy density is color coded.'
    ),
    'fig:2': (
        '(a)-(d) Sequence of stretched vesicles with fixed area and $C_s=0$. (d) At the '
        'maximum stretching, the vesicle consists of two discs joined along their '
        'boundary. The bending energy density is color coded.'
    ),
    'fig:3': (
        '(a)-(f) Sequence of stretched vesicles with fixed volume and $C_s=0$. (f) At the '
        'maximum stretching, the vesicle adopts a discocyte shape. The bending energy '
        'density is color coded.'
    ),
    'fig:4': (
        '(a)-(d) Sequence of vesicles corresponding to a branch of a bifurcation with '
        'fixed area and $C_s=2\\sqrt{2}/R_S$ and (e) $C_s=3/R_S$. The bending energy '
        'density is color coded.'
    ),
    'fig:5': (
        'Axisymmetric membrane constrained by a ring at the equator. The meridian is '
        'parametrized by its arclength $l$, and $\\Theta$ is the angle that the tangent '
        'vector $\\bfe_l$ makes with the radial direction $\\hat{\\bm{\\rho}}$. The '
        'integration contour $\\Gamma$ on the cap $\\mathrm{S}$ of the surface is shown '
        'with a dashed line.'
    ),
    'fig:6': (
        '(a)-(e) Sequence of constricted vesicles with $a=1$ and $c_s=0$ as $r_0$ is '
        'decreased. (e) For a very small radius, the vesicle is constituted by two '
        'quasispherical vesicles connected by a small catenoid-like neck. (f) '
        'Magnification of the profile curve of the small neck (the solid line corresponds '
        'to the numerical solution and the black dashed line to the catenoid). The scaled '
        'bending energy density is color coded.'
    ),
    'fig:7': (
        '(a)-(e) Sequence of stretched vesicles with $a=1$ and $c_s=0$ as $r_0$ is '
        'increased. The scaled bending energy density is color coded.'
    ),
    'fig:8': (
        '(a)-(f) Sequence of vesicles with $a=1$ and $c_s=2\\sqrt{2}$ corresponding to the '
        'first branch ($\\medbullet$ $r^a_{01} < r_0 < r_{02}^a$ $\\blacksquare$) as $r_0$ '
        'is increased. The scaled bending energy density is color coded.'
    ),
    'fig:9': (
        '(a)-(e) Sequence of vesicles with $a=1$ and $c_s=2\\sqrt{2}$ corresponding to the '
        'second branch ($\\blacktriangle$ $r^a_{03} < r_0 < r_{02}^a$ $\\blacksquare$) as '
        '$r_0$ is decreased. The scaled bending energy density is color coded.'
    ),
    'fig:10': (
        '(a)-(c) Vesicles with $a=1$ and $c_s=3$ corresponding to the second branch and '
        'with vanishingly small necks. The scaled bending energy density is color coded.'
    ),
    'TableI': (
        'Numerical values of $r_0$ for vesicles with $a=1$ corresponding to the '
        'bifurcations and their branches, which are indicated with the respective symbols '
        'in Figs. \\ref{fig:8}, \\ref{fig:9} and \\ref{fig:11}-\\ref{fig:15}.'
    ),
    'fig:11': (
        'Dependence of $\\dot{\\Theta}_0$ and $\\ddot{\\Theta}_0$ on $r_0$ for membranes with '
        '$a=1$. The first and second branches are demarcated with the symbols '
        '$(\\medbullet,\\blacksquare)$ and $(\\blacktriangle,\\blacksquare)$ respectively. '
        'The dashed line represents configurations with very small necks.'
    ),
    'TableII': (
        'Numerical values of quantities of vesicles with $a=1$ and different values of '
        '$c_s$ in the limit of maximum constriction.'
    ),
    'fig:12': (
        'Lagrange multiplier $\\mu$ as a function of $r_0$ for membranes with $a=1$. The '
        'insets show values close to the limit of maximum constriction. The first and '
        'second branches are demarcated with the symbols $(\\medbullet,\\blacksquare)$ and '
        '$(\\blacktriangle,\\blacksquare)$, respectively. The dashed line represents '
        'configurations with very small necks.'
    ),
    'fig:13': (
        'Total length of the generating curve $2 \\ell_p$ and volume $v$ as functions of '
        '$r_0$ for membranes with $a=1$. The first and second branches are demarcated '
        'with the symbols $(\\medbullet,\\blacksquare)$ and '
        '$(\\blacktriangle,\\blacksquare)$, respectively. The dashed lines represent '
        'configurations with very small necks.'
    ),
    'fig:14': (
        'Scaled total energy $h_B$ as a function of $r_0$ for membranes with $a=1$. The '
        'first and second branches are demarcated with the symbols '
        '$(\\medbullet,\\blacksquare)$ and $(\\blacktriangle,\\blacksquare)$, respectively. '
        'The dashed line represents configurations with very small necks.'
    ),
    'fig:15': (
        'Scaled total force $f_0$ as a function of $r_0$ for membranes with $a=1$. The '
        'first and second branches are demarcated with the symbols '
        '$(\\medbullet,\\blacksquare)$ and $(\\blacktriangle,\\blacksquare)$, respectively. '
        'The dashed line represents configurations with very small necks.'
    ),
    'fig:16': (
        'Mean curvature as a function of the arclength of configurations with $a=1$ in '
        'the region close to the neck. At the equator its value is given by spontaneous '
        'curvature and away from the equator its value tends to the mean curvature of the '
        'quasispherical membrane, $k_a=2\\sqrt{2}$. The solid lines correspond to the '
        'numerical data and the dashed lines to plots of the first order correction '
        '$\\tilde{k}_{(1)}/r_0$.'
    ),
    'fig:17': (
        'Profile curve of the narrow neck of the vesicle in the limit of maximum '
        'constriction: the solid line corresponds to the first-order deformed catenoid '
        'and the black dashed line to the original catenoid. The magnitude of the '
        'perturbation has been augmented for illustration purposes. The bending energy '
        'density is color coded.'
    ),
    'fig:18': (
        'Profile curve of the vesicle near the equatorial region in the disk limit. The '
        'osculating circle of radius $\\rho_D$ is shown with a dashed line. The scaled '
        'bending energy density is color coded.'
    ),
    'fig:19': (
        '(a)-(e) Sequence of vesicle configurations with $v=1$ and $c_s=0$ as $r_0$ is '
        'decreased. The scaled bending energy density is color coded.'
    ),
    'fig:20': (
        '(a)-(e) Sequence of vesicle configurations with $v=1$ and $c_s=0$ as $r_0$ is '
        'increased. The scaled bending energy density is color coded.'
    ),
    'fig:21': (
        '(a)-(e) Sequence of vesicle configurations with $v=1$ and $c_s=2^{4/3}$ of the '
        'first branch ($\\medbullet$ $r^v_{01} < r_0 < r^v_{02}$ $\\blacksquare$) as $r_0$ '
        'is increased. The scaled bending energy density is color coded.'
    ),
    'fig:22': (
        '(a)-(e) Sequence of vesicle configurations with $v=1$ and $c_s=2^{4/3}$ of the '
        'second branch ($\\blacktriangle$ $r^v_{03} < r_0 < r^v_{04}$ $\\Diamondblack$) as '
        '$r_0$ is increased. The scaled bending energy density is color coded.'
    ),
    'fig:23': (
        'Mean curvature along the neck as a function of the scaled arclength of '
        'configurations with $v=1$. At the equator its value is given by $c_s$ and away '
        'from the equator its value tends to the mean curvature of the quasispherical '
        'membrane, $k_v=2^{4/3}$. The solid lines correspond to the numerical data and '
        'the dashed lines to scaled first order correction $\\tilde{k}_{(1)}/r_0$.'
    ),
    'TableIII': (
        'Numerical values of quantities of vesicles with $v=1$ and different values of '
        '$c_s$ in the limits of maximum constriction and self-contact.'
    ),
    'TableIV': (
        'Numerical values of $r_0$ for vesicles with $v=1$ corresponding to the '
        'bifurcations and their branches, which are indicated with the corresponding '
        'symbols in Figs. \\ref{fig:21}, \\ref{fig:22}, and \\ref{fig:24}-\\ref{fig:28}.'
    ),
    'fig:24': (
        'Dependence of $\\dot{\\Theta}_0$ and $\\ddot{\\Theta}_0$ on $r_0$ for membranes with '
        '$v=1$. The first and second branches are demarcated with the symbols '
        '$(\\medbullet,\\blacksquare)$ and $(\\blacktriangle,\\Diamondblack)$, respectively. '
        'The dashed lines represent configurations with very small necks.'
    ),
    'fig:25': (
        'Scaled pressure difference $\\mrmp$ as a function of $r_0$ for membranes with '
        '$v=1$. The first and second branches are demarcated with the symbols '
        '$(\\medbullet,\\blacksquare)$ and $(\\blacktriangle,\\Diamondblack)$, respectively. '
        'The dashed lines represent configurations with very small necks.'
    ),
    'fig:26': (
        'Total length of the generating curve $2\\ell_p$ and scaled area $a$ as functions '
        'of $r_0$ for membranes with $v=1$. The first and second branches are demarcated '
        'with the symbols $(\\medbullet,\\blacksquare)$ and '
        '$(\\blacktriangle,\\Diamondblack)$, respectively. The dashed lines represent '
        'configurations with very small necks.'
    ),
    'fig:27': (
        'Scaled total energy $h_B$ as a function of $r_0$ for membranes with $v=1$. The '
        'first and second branches are demarcated with the symbols '
        '$(\\medbullet,\\blacksquare)$ and $(\\blacktriangle,\\Diamondblack)$, respectively. '
        'The dashed lines represent configurations with very small necks.'
    ),
    'fig:28': (
        'Scaled total force $f_0$ as function of $r_0$ for membranes with $v=1$. The '
        'first and second branches are demarcated with the symbols '
        '$(\\medbullet,\\blacksquare)$ and $(\\blacktriangle,\\Diamondblack)$, respectively. '
        'The dashed lines represent configurations with very small necks.'
    ),
}

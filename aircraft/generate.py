#!/usr/bin/env python3
"""Generate the flexair example aircraft `transport` (flexible and rigid) with full provenance.

    python3 aircraft/generate.py            # writes aircraft/transport.toml, transport.yaml,
                                            # transport_rigid.toml and the generated part of
                                            # aircraft/README.md
    python3 aircraft/generate.py --check    # compute and check only, write nothing

Dependencies: Python >= 3.11 (tomllib) and numpy. Deterministic: no random numbers; every float
written is rounded to 10 significant digits so that the files do not depend on the last bits of
the local BLAS, and all checks run on the rounded model as written.

What it builds (see aircraft/README.md for the sources and the method of every number):

  * a generic flexible four-engine long-range transport of the A340-300 / 747 class, like the
    example of the DLR paper (Looye, AIAA-99-4192): 260 t, S = 380 m^2, b = 60 m, MAC 7.19 m;
  * rigid aerodynamics as a coefficient build-up (wind-axis CL, CD, CY; body-axis Cl, Cm, Cn
    about the CG) from DATCOM-like handbook methods and strip theory, cross-checked against
    published Boeing 747 derivatives;
  * a free-free 3-D beam finite-element model (fuselage, wings with engines and fuel, horizontal
    and vertical tail) solved for its elastic modes (mean axes), split exactly into symmetric
    and antisymmetric sets;
  * quasi-steady generalized aerodynamic forces (A0, A1) from strip theory on the same beams;
  * checks: classical (Nelson) and numerically linearized rigid-body modes, trim, and the
    eigenvalues of the coupled rigid + elastic + aero system at the default condition and along
    a dynamic-pressure sweep. The script fails (non-zero exit) when a requirement is not met.

Frame of the files: body axes (x forward, y right, z down) with the origin at the CG.
"""

from __future__ import annotations

import math
import os
import sys
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DEG = math.pi / 180.0
G0 = 9.80665
FT = 0.3048
SLUG_FT2 = 1.3558179483314004  # kg m^2 per slug ft^2
LB = 0.45359237

CHECK_ONLY = "--check" in sys.argv[1:]


def fail(msg: str) -> None:
    print(f"REQUIREMENT FAILED: {msg}", file=sys.stderr)
    raise SystemExit(1)


def require(cond: bool, msg: str) -> None:
    if not cond:
        fail(msg)


# =============================================================================================
# 1. Atmosphere: U.S. Standard Atmosphere 1976, geometric altitude in (as flexair-core).
# =============================================================================================

_R0_EARTH = 6_356_766.0
_M0 = 28.9644
_RSTAR = 8314.32
_R_AIR = _RSTAR / _M0
_LAYERS = [
    (0.0, 288.15, -0.0065),
    (11_000.0, 216.65, 0.0),
    (20_000.0, 216.65, 0.001),
    (32_000.0, 228.65, 0.0028),
    (47_000.0, 270.65, 0.0),
    (51_000.0, 270.65, -0.0028),
    (71_000.0, 214.65, -0.002),
]


def _layer(p_b, t_b, lapse, dh):
    k = G0 * _M0 / _RSTAR
    if lapse == 0.0:
        return t_b, p_b * math.exp(-k * dh / t_b)
    t = t_b + lapse * dh
    return t, p_b * (t_b / t) ** (k / lapse)


_P_BASE = [101_325.0]
for _i in range(1, len(_LAYERS)):
    _hb, _tb, _lb = _LAYERS[_i - 1]
    _P_BASE.append(_layer(_P_BASE[-1], _tb, _lb, _LAYERS[_i][0] - _hb)[1])


def atmosphere(h_geometric: float):
    """(density kg/m^3, speed of sound m/s, temperature K, pressure Pa) at geometric altitude."""
    h = min(max(h_geometric, -5000.0), 86_000.0)
    hg = _R0_EARTH * h / (_R0_EARTH + h)
    i = 0
    while i + 1 < len(_LAYERS) and hg >= _LAYERS[i + 1][0]:
        i += 1
    hb, tb, lb = _LAYERS[i]
    t, p = _layer(_P_BASE[i], tb, lb, hg - hb)
    return p / (_R_AIR * t), math.sqrt(1.4 * _R_AIR * t), t, p


RHO0 = atmosphere(0.0)[0]

# =============================================================================================
# 2. Design data (construction frame: body axes with the origin at the nose, x forward,
#    y right, z down; a fuselage station x_s metres aft of the nose is at x = -x_s).
# =============================================================================================

# Default flight condition (the file's initial condition and the point of every check).
ALT = 10_000.0  # m, geometric
TAS = 240.0  # m/s  (Mach 0.801 at 10 km ISA)

MASS_TOTAL = 260_000.0  # kg, mid-cruise

# Fuselage (A340-300 class: length 63.7 m, diameter 5.64 m).
FUS_L = 63.7
FUS_D = 5.64
FUS_R = FUS_D / 2

# Wing: trapezoidal reference planform.
WING = dict(
    S=380.0,  # m^2 reference area (trapezoid through the fuselage)
    b=60.0,  # m span
    taper=0.22,
    sweep_c4=30.0 * DEG,
    dihedral=5.0 * DEG,
    z_root=1.8,  # m below the fuselage axis at the centreline (low wing)
    ea=0.40,  # elastic axis (wing-box centroid) as a fraction of the local chord
    cg_struct=0.43,  # chordwise CG of wing structure incl. high-lift devices and surfaces
    t_c=0.11,  # mean thickness ratio (for the Korn drag-divergence estimate)
    alpha0=-3.0 * DEG,  # zero-lift angle of the wing-body relative to the body x axis
    cm_ac=-0.09,  # wing-body pitching moment about its aerodynamic centre
)
# Horizontal tail.
HT = dict(S=80.0, b=19.4, taper=0.35, sweep_c4=33.0 * DEG, dihedral=6.0 * DEG,
          x_apex=54.5, z_root=-0.5, ea=0.40, eta=0.90)
# Vertical tail (span = height above the fuselage top).
VT = dict(S=50.0, b=9.8, taper=0.33, sweep_c4=40.0 * DEG, x_apex=52.5, z_root=-2.4, ea=0.40)

# Control surfaces: spanwise extent (fraction of the surface semispan / height), chord ratio.
ELEVATOR = dict(span=(0.10, 0.95), chord_ratio=0.30)
AILERON = dict(span=(0.74, 0.94), chord_ratio=0.25)
RUDDER = dict(span=(0.05, 0.95), chord_ratio=0.32)

# Engines (right wing stations; each engine of the CFM56-5C class: 151 kN, 5.4 t installed).
ENGINE_THRUST_SL = 151_000.0  # N per engine, sea-level static
ENGINE_MASS = 5_400.0  # kg per engine incl. nacelle and pylon
ENGINE_Y = dict(engine_inner=11.4, engine_outer=20.4)  # m, 0.38 and 0.68 semispan
ENGINE_FWD = 2.6  # m, engine CG ahead of the local wing leading edge
ENGINE_DOWN = 2.0  # m, engine CG (thrust line) below the local wing reference plane
ENGINE_SPOOL_TAU = 1.5  # s

# Mass items (kg).
WING_STRUCT_PER_SIDE = 13_500.0
WING_FUEL_PER_SIDE = 40_000.0  # mid-cruise; tank from side of body to 0.85 semispan
CENTRE_FUEL = 16_000.0
MAIN_GEAR_PER_SIDE = 3_500.0  # wing-mounted main gear (retracted), y = 5.5 m
CENTRE_GEAR = 2_000.0
NOSE_GEAR = 1_300.0
COCKPIT_AVIONICS = 1_500.0
APU = 600.0
HT_MASS_PER_SIDE = 1_750.0
VT_MASS = 2_300.0
# The fuselage group (structure, systems, furnishing, operator items, payload) is the rest.

# Stiffness (root values; distributions below). Tuned so that the first symmetric wing
# bending is about 1.3 Hz and the fuselage's first vertical bending about 2.8 Hz, typical of
# this class at mid-cruise fuel.
E_WING_FLAP_ROOT = 7.6e9  # N m^2, out-of-plane bending EI at the side of body
WING_STIFF_EXP = 3.4  # EI, GJ ~ (c / c_root)^exp
WING_GJ_RATIO = 1.1  # GJ / EI_flap (thin-walled box 4 G w / (E (w + h)) ~ 1.2)
WING_CHORD_RATIO = 5.0  # EI_in-plane / EI_flap
FUS_EI = 2.6e10  # N m^2, vertical and lateral bending, mid fuselage
FUS_GJ = 2.0e10
HT_EI_ROOT = 3.5e9
VT_EI_ROOT = 6.0e9

STRUCT_DAMPING = 0.02


def trapezoid(S, b, taper, sweep_c4):
    """Reference trapezoid: root chord, tip chord, MAC, y of MAC, tan(LE sweep)."""
    s = b / 2
    cr = 2 * S / (b * (1 + taper))
    ct = taper * cr
    mac = 2 / 3 * cr * (1 + taper + taper**2) / (1 + taper)
    y_mac = b / 6 * (1 + 2 * taper) / (1 + taper)
    aspect = b * b / S
    tan_le = math.tan(sweep_c4) + (1 - taper) / (aspect * (1 + taper))
    return dict(s=s, cr=cr, ct=ct, mac=mac, y_mac=y_mac, A=aspect, tan_le=tan_le)


WG = trapezoid(WING["S"], WING["b"], WING["taper"], WING["sweep_c4"])
HG = trapezoid(HT["S"], HT["b"], HT["taper"], HT["sweep_c4"])
VG = trapezoid(2 * VT["S"], 2 * VT["b"], VT["taper"], VT["sweep_c4"])  # as a half of a wing


def chord_at(g, eta):
    return g["cr"] * (1 - (1 - g["ct"] / g["cr"]) * eta)


def tan_sweep(g, frac):
    """tan of the sweep of the line at chord fraction `frac`."""
    return g["tan_le"] - frac * (g["cr"] - g["ct"]) / g["s"]


# =============================================================================================
# 3. Structure: 3-D Euler-Bernoulli frame elements (Przemieniecki), lumped masses, rigid links.
# =============================================================================================


class Structure:
    def __init__(self):
        self.pos = []  # node positions (construction frame)
        self.mass = []  # per node: 6x6 mass matrix
        self.elems = []  # dicts: n1, n2, EA, GJ, EIy, EIz, e3ref, member
        self.slaves = {}  # slave node -> master node (rigid link)
        self.member_nodes = {}  # member name -> ordered node list
        self.mirror = {}  # node -> mirror node

    def node(self, p):
        self.pos.append(np.array(p, dtype=float))
        self.mass.append(np.zeros((6, 6)))
        return len(self.pos) - 1

    def add_point_mass(self, n, m, at, j_own=None):
        """Point mass m at position `at` (construction frame), rigidly attached to node n."""
        d = np.asarray(at, float) - self.pos[n]
        t = np.hstack([np.eye(3), -skew(d)])  # v = u + theta x d = u - [d]x theta
        mm = m * t.T @ t
        if j_own is not None:
            mm[3:, 3:] += j_own
        self.mass[n] += mm


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def local_axes(p1, p2, e3ref):
    e1 = p2 - p1
    length = np.linalg.norm(e1)
    e1 = e1 / length
    e3 = np.asarray(e3ref, float) - np.dot(e3ref, e1) * e1
    e3 /= np.linalg.norm(e3)
    e2 = np.cross(e3, e1)
    return np.vstack([e1, e2, e3]), length


def beam_k_local(L, EA, GJ, EIy, EIz, part=None):
    """12x12 local stiffness. DOFs (u, v, w, tx, ty, tz) at node 1 then node 2; v/tz bend with
    EIz (x-y plane), w/ty with EIy (x-z plane). `part` selects one contribution."""
    k = np.zeros((12, 12))
    if part in (None, "axial"):
        a = EA / L
        k[0, 0] += a; k[6, 6] += a; k[0, 6] -= a; k[6, 0] -= a
    if part in (None, "torsion"):
        t = GJ / L
        k[3, 3] += t; k[9, 9] += t; k[3, 9] -= t; k[9, 3] -= t
    if part in (None, "bend_z"):
        e = EIz
        idx = [1, 5, 7, 11]
        kb = np.array([[12, 6 * L, -12, 6 * L],
                       [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                       [-12, -6 * L, 12, -6 * L],
                       [6 * L, 2 * L * L, -6 * L, 4 * L * L]]) * e / L**3
        k[np.ix_(idx, idx)] += kb
    if part in (None, "bend_y"):
        e = EIy
        idx = [2, 4, 8, 10]
        kb = np.array([[12, -6 * L, -12, -6 * L],
                       [-6 * L, 4 * L * L, 6 * L, 2 * L * L],
                       [-12, 6 * L, 12, 6 * L],
                       [-6 * L, 2 * L * L, 6 * L, 4 * L * L]]) * e / L**3
        k[np.ix_(idx, idx)] += kb
    return k


def elem_transform(lam):
    t = np.zeros((12, 12))
    for i in range(4):
        t[3 * i:3 * i + 3, 3 * i:3 * i + 3] = lam
    return t


def gauss_integrate(f, a, b, n=6):
    x, w = np.polynomial.legendre.leggauss(n)
    xm, xr = 0.5 * (a + b), 0.5 * (b - a)
    return sum(wi * f(xm + xr * xi) for xi, wi in zip(x, w)) * xr


def piecewise_integrate(f, a, b, kinks, n=6):
    pts = [a] + [k for k in kinks if a < k < b] + [b]
    return sum(gauss_integrate(f, p, q, n) for p, q in zip(pts[:-1], pts[1:]))


def merge_stations(stations, tol):
    out = []
    for s in sorted(stations):
        if not out or s - out[-1] > tol:
            out.append(s)
    return out


def build_structure(x_le0: float):
    """The whole airframe for a wing apex (leading edge at the centreline) at station x_le0."""
    st = Structure()
    cr = WG["cr"]
    s_w = WG["s"]

    def wing_ea_point(y):
        """Elastic-axis point of the right wing at span station y (construction frame)."""
        c = chord_at(WG, y / s_w)
        x_s = x_le0 + y * WG["tan_le"] + WING["ea"] * c
        return np.array([-x_s, y, WING["z_root"] - y * math.tan(WING["dihedral"])])

    x_ea_root = -wing_ea_point(0.0)[0]
    ht_ea_root_x = HT["x_apex"] + HT["ea"] * HG["cr"]
    vt_ea_root_x = VT["x_apex"] + VT["ea"] * VG["cr"]

    # ---------------- fuselage ----------------
    stations = list(np.linspace(0.0, FUS_L, 22)) + [x_ea_root, ht_ea_root_x, vt_ea_root_x]
    stations = merge_stations(stations, 1.0)
    # keep the special stations exact
    for special in (x_ea_root, ht_ea_root_x, vt_ea_root_x):
        k = int(np.argmin([abs(s - special) for s in stations]))
        stations[k] = special
    fus_nodes = [st.node([-xs, 0.0, 0.0]) for xs in stations]
    st.member_nodes["fuselage"] = fus_nodes
    for n in fus_nodes:
        st.mirror[n] = n

    def fus_shape(xs):  # stiffness distribution along the fuselage (1 at the wing box)
        if xs < 8.0:
            return 0.12 + 0.88 * (xs / 8.0) ** 1.5 * 0.6
        if xs < 20.0:
            return 0.65 + 0.35 * (xs - 8.0) / 12.0
        if xs < 40.0:
            return 1.0
        if xs < FUS_L:
            return max(0.08, 1.0 - 0.92 * ((xs - 40.0) / (FUS_L - 40.0)) ** 1.3)
        return 0.08

    def fus_mass_shape(xs):  # relative mass per length
        if xs < 8.0:
            return 0.35 + 0.65 * xs / 8.0
        if xs < 50.0:
            return 1.0
        return 1.0 - 0.7 * (xs - 50.0) / (FUS_L - 50.0)

    for a, b in zip(fus_nodes[:-1], fus_nodes[1:]):
        xm = 0.5 * (-st.pos[a][0] - st.pos[b][0])
        f = fus_shape(xm)
        st.elems.append(dict(n1=a, n2=b, EA=1e12, GJ=FUS_GJ * f, EIy=FUS_EI * f, EIz=FUS_EI * f,
                             e3ref=[0.0, 0.0, -1.0], member="fuselage"))

    # fuselage group mass is the remainder of the total
    fixed = (2 * (WING_STRUCT_PER_SIDE + WING_FUEL_PER_SIDE + MAIN_GEAR_PER_SIDE + HT_MASS_PER_SIDE)
             + 4 * ENGINE_MASS + CENTRE_FUEL + CENTRE_GEAR + NOSE_GEAR + COCKPIT_AVIONICS + APU
             + VT_MASS)
    m_fus_group = MASS_TOTAL - fixed
    st.m_fus_group = m_fus_group
    norm = gauss_integrate(fus_mass_shape, 0.0, 8.0) + gauss_integrate(fus_mass_shape, 8.0, 50.0) \
        + gauss_integrate(fus_mass_shape, 50.0, FUS_L)
    mprime = lambda xs: m_fus_group * fus_mass_shape(xs) / norm
    for e in [el for el in st.elems if el["member"] == "fuselage"]:
        a, b = e["n1"], e["n2"]
        xa, xb = -st.pos[a][0], -st.pos[b][0]
        L = xb - xa
        m_el = piecewise_integrate(mprime, xa, xb, (8.0, 50.0))
        x_c = piecewise_integrate(lambda x: x * mprime(x), xa, xb, (8.0, 50.0)) / m_el
        # split to the nodes preserving mass and first moment
        ma = m_el * (xb - x_c) / L
        mb = m_el - ma
        for n, mn in ((a, ma), (b, mb)):
            # shell plus floor/payload: polar radius of gyration 0.8 R, lateral/vertical 0.6 R
            j = mn * np.diag([(0.8 * FUS_R) ** 2, (0.6 * FUS_R) ** 2 + L * L / 12,
                              (0.6 * FUS_R) ** 2 + L * L / 12])
            st.add_point_mass(n, mn, st.pos[n], j)

    def fus_node_near(xs):
        return fus_nodes[int(np.argmin([abs(-st.pos[n][0] - xs) for n in fus_nodes]))]

    for m, xs, z in ((COCKPIT_AVIONICS, 3.0, 0.0), (NOSE_GEAR, 5.5, 1.5), (APU, 62.0, -0.3),
                     (CENTRE_GEAR, x_ea_root + 2.5, 1.8), (CENTRE_FUEL, x_ea_root, 1.8)):
        n = fus_node_near(xs)
        st.add_point_mass(n, m, [-xs, 0.0, z])

    # ---------------- wings ----------------
    ys = [0.0, FUS_R, 5.5] + list(np.linspace(FUS_R, s_w, 12)) + list(ENGINE_Y.values())
    ys = merge_stations(ys, 0.9)
    for special in [0.0, FUS_R, 5.5, s_w] + list(ENGINE_Y.values()):
        k = int(np.argmin([abs(y - special) for y in ys]))
        ys[k] = special
    root = st.node(wing_ea_point(0.0))
    st.mirror[root] = root
    st.slaves[root] = fus_node_near(x_ea_root)
    right = [root] + [st.node(wing_ea_point(y)) for y in ys[1:]]
    left = [root]
    for n in right[1:]:
        p = st.pos[n].copy()
        p[1] = -p[1]
        m = st.node(p)
        st.mirror[n] = m
        st.mirror[m] = n
        left.append(m)
    st.member_nodes["wing_right"] = right
    st.member_nodes["wing_left"] = left

    def wing_ei(y):
        c = chord_at(WG, max(y, FUS_R) / s_w)
        return E_WING_FLAP_ROOT * (c / chord_at(WG, FUS_R / s_w)) ** WING_STIFF_EXP

    fuel_y0, fuel_y1 = FUS_R, 0.85 * s_w
    fuel_norm = gauss_integrate(lambda y: chord_at(WG, y / s_w) ** 2, fuel_y0, fuel_y1, 10)
    struct_norm = gauss_integrate(lambda y: chord_at(WG, y / s_w), 0.0, s_w, 10)

    def wing_struct_m(y):
        return WING_STRUCT_PER_SIDE * chord_at(WG, y / s_w) / struct_norm

    def wing_fuel_m(y):
        return WING_FUEL_PER_SIDE * chord_at(WG, y / s_w) ** 2 / fuel_norm

    for side, nodes in (("right", right), ("left", left)):
        sgn = 1.0 if side == "right" else -1.0
        for a, b in zip(nodes[:-1], nodes[1:]):
            ya, yb = abs(st.pos[a][1]), abs(st.pos[b][1])
            ym = 0.5 * (ya + yb)
            ei = wing_ei(ym) * (1.3 if ym < FUS_R else 1.0)  # carry-through box
            st.elems.append(dict(n1=a, n2=b, EA=1e12, GJ=WING_GJ_RATIO * ei, EIy=ei,
                                 EIz=WING_CHORD_RATIO * ei, e3ref=[0.0, 0.0, -1.0],
                                 member="wing"))
            lam, L = local_axes(st.pos[a], st.pos[b], [0.0, 0.0, -1.0])
            # split distributed mass (structure + fuel) over the element ends
            for (y0, y1, n) in ((ya, ym, a), (ym, yb, b)):
                ms = gauss_integrate(wing_struct_m, y0, y1)
                f0, f1 = max(y0, fuel_y0), min(y1, fuel_y1)
                mf = gauss_integrate(wing_fuel_m, f0, f1) if f1 > f0 else 0.0
                c = chord_at(WG, 0.5 * (y0 + y1) / s_w)
                lseg = (y1 - y0) / math.cos(WING["dihedral"])
                for mm, frac in ((ms, WING["cg_struct"]), (mf, WING["ea"])):
                    if mm <= 0.0:
                        continue
                    d = np.array([-(frac - WING["ea"]) * c, 0.0, 0.0])
                    # chordwise spread: radius of gyration 0.22 c about the section CG
                    j_loc = mm * np.diag([(0.22 * c) ** 2, lseg**2 / 12 + (0.03 * c) ** 2,
                                          (0.22 * c) ** 2 + lseg**2 / 12])
                    st.add_point_mass(n, mm, st.pos[n] + d, lam.T @ j_loc @ lam)
        # main gear and engines
        n_gear = nodes[int(np.argmin([abs(abs(st.pos[n][1]) - 5.5) for n in nodes]))]
        st.add_point_mass(n_gear, MAIN_GEAR_PER_SIDE, st.pos[n_gear] + np.array([0.0, 0.0, 1.0]))
        for name, ye in ENGINE_Y.items():
            n = nodes[int(np.argmin([abs(abs(st.pos[k][1]) - ye) for k in nodes]))]
            p = engine_cg(x_le0, ye)
            p[1] *= sgn
            r, ln = 1.15, 5.0
            j = ENGINE_MASS * np.diag([r * r / 2, (3 * r * r + ln * ln) / 12, (3 * r * r + ln * ln) / 12])
            st.add_point_mass(n, ENGINE_MASS, p, j)

    # ---------------- horizontal tail ----------------
    def ht_ea_point(y):
        c = chord_at(HG, y / HG["s"])
        x_s = HT["x_apex"] + y * HG["tan_le"] + HT["ea"] * c
        return np.array([-x_s, y, HT["z_root"] - y * math.tan(HT["dihedral"])])

    ht_root = st.node(ht_ea_point(0.0))
    st.mirror[ht_root] = ht_root
    st.slaves[ht_root] = fus_node_near(ht_ea_root_x)
    hys = list(np.linspace(0.0, HG["s"], 7))
    hr = [ht_root] + [st.node(ht_ea_point(y)) for y in hys[1:]]
    hl = [ht_root]
    for n in hr[1:]:
        p = st.pos[n].copy()
        p[1] = -p[1]
        m = st.node(p)
        st.mirror[n] = m
        st.mirror[m] = n
        hl.append(m)
    st.member_nodes["htail_right"] = hr
    st.member_nodes["htail_left"] = hl
    ht_norm = gauss_integrate(lambda y: chord_at(HG, y / HG["s"]), 0.0, HG["s"])
    for nodes in (hr, hl):
        for a, b in zip(nodes[:-1], nodes[1:]):
            ya, yb = abs(st.pos[a][1]), abs(st.pos[b][1])
            ym = 0.5 * (ya + yb)
            c = chord_at(HG, ym / HG["s"])
            ei = HT_EI_ROOT * (c / HG["cr"]) ** 3.4
            st.elems.append(dict(n1=a, n2=b, EA=1e11, GJ=0.6 * ei, EIy=ei, EIz=5 * ei,
                                 e3ref=[0.0, 0.0, -1.0], member="htail"))
            lam, L = local_axes(st.pos[a], st.pos[b], [0.0, 0.0, -1.0])
            for (y0, y1, n) in ((ya, ym, a), (ym, yb, b)):
                mm = HT_MASS_PER_SIDE * gauss_integrate(lambda y: chord_at(HG, y / HG["s"]), y0, y1) / ht_norm
                cc = chord_at(HG, 0.5 * (y0 + y1) / HG["s"])
                d = np.array([-0.05 * cc, 0.0, 0.0])
                j_loc = mm * np.diag([(0.22 * cc) ** 2, (y1 - y0) ** 2 / 12, (0.22 * cc) ** 2])
                st.add_point_mass(n, mm, st.pos[n] + d, lam.T @ j_loc @ lam)

    # ---------------- vertical tail ----------------
    def vt_ea_point(zh):
        c = chord_at(VG, zh / VG["s"])
        x_s = VT["x_apex"] + zh * VG["tan_le"] + VT["ea"] * c
        return np.array([-x_s, 0.0, VT["z_root"] - zh])

    vt_root = st.node(vt_ea_point(0.0))
    st.mirror[vt_root] = vt_root
    st.slaves[vt_root] = fus_node_near(vt_ea_root_x)
    vzs = list(np.linspace(0.0, VG["s"], 6))
    vn = [vt_root] + [st.node(vt_ea_point(z)) for z in vzs[1:]]
    for n in vn:
        st.mirror[n] = n
    st.member_nodes["vtail"] = vn
    vt_norm = gauss_integrate(lambda z: chord_at(VG, z / VG["s"]), 0.0, VG["s"])
    for a, b in zip(vn[:-1], vn[1:]):
        za, zb = -(st.pos[a][2] - VT["z_root"]), -(st.pos[b][2] - VT["z_root"])
        zm = 0.5 * (za + zb)
        c = chord_at(VG, zm / VG["s"])
        ei = VT_EI_ROOT * (c / VG["cr"]) ** 3.4
        # local e3 = lateral (y): EIy is the out-of-plane (lateral) bending of the fin
        st.elems.append(dict(n1=a, n2=b, EA=1e11, GJ=0.6 * ei, EIy=ei, EIz=5 * ei,
                             e3ref=[0.0, 1.0, 0.0], member="vtail"))
        lam, L = local_axes(st.pos[a], st.pos[b], [0.0, 1.0, 0.0])
        for (z0, z1, n) in ((za, zm, a), (zm, zb, b)):
            mm = VT_MASS * gauss_integrate(lambda z: chord_at(VG, z / VG["s"]), z0, z1) / vt_norm
            cc = chord_at(VG, 0.5 * (z0 + z1) / VG["s"])
            d = np.array([-0.05 * cc, 0.0, 0.0])
            j_loc = mm * np.diag([(0.22 * cc) ** 2, (z1 - z0) ** 2 / 12, (0.22 * cc) ** 2])
            st.add_point_mass(n, mm, st.pos[n] + d, lam.T @ j_loc @ lam)

    st.x_le0 = x_le0
    st.x_ea_root = x_ea_root
    return st


def engine_cg(x_le0, y):
    """Right engine CG (on its thrust line) at span station y (construction frame)."""
    s_w = WG["s"]
    x_s = x_le0 + y * WG["tan_le"] - ENGINE_FWD
    z = WING["z_root"] - y * math.tan(WING["dihedral"]) + ENGINE_DOWN
    return np.array([-x_s, y, z])


# ---------------------------------------------------------------------------------------------
# Assembly, constraints, rigid-body properties
# ---------------------------------------------------------------------------------------------


def assemble(st: Structure):
    nn = len(st.pos)
    nd = 6 * nn
    K = np.zeros((nd, nd))
    M = np.zeros((nd, nd))
    for e in st.elems:
        lam, L = local_axes(st.pos[e["n1"]], st.pos[e["n2"]], e["e3ref"])
        T = elem_transform(lam)
        kg = T.T @ beam_k_local(L, e["EA"], e["GJ"], e["EIy"], e["EIz"]) @ T
        idx = list(range(6 * e["n1"], 6 * e["n1"] + 6)) + list(range(6 * e["n2"], 6 * e["n2"] + 6))
        K[np.ix_(idx, idx)] += kg
        e["T"] = T
        e["L"] = L
        e["idx"] = idx
    for n in range(nn):
        M[6 * n:6 * n + 6, 6 * n:6 * n + 6] += st.mass[n]
    # constraints: u_full = G u_master
    masters = [n for n in range(nn) if n not in st.slaves]
    col = {n: i for i, n in enumerate(masters)}
    G = np.zeros((nd, 6 * len(masters)))
    for n in range(nn):
        if n in st.slaves:
            m = st.slaves[n]
            d = st.pos[n] - st.pos[m]
            c = 6 * col[m]
            G[6 * n:6 * n + 3, c:c + 3] = np.eye(3)
            G[6 * n:6 * n + 3, c + 3:c + 6] = -skew(d)
            G[6 * n + 3:6 * n + 6, c + 3:c + 6] = np.eye(3)
        else:
            c = 6 * col[n]
            G[6 * n:6 * n + 6, c:c + 6] = np.eye(6)
    return K, M, G, masters, col


def rigid_modes(st: Structure, origin):
    """Full-DOF matrix of the 6 rigid-body motions (translations, rotations about `origin`)."""
    nn = len(st.pos)
    R = np.zeros((6 * nn, 6))
    for n in range(nn):
        d = st.pos[n] - origin
        R[6 * n:6 * n + 3, 0:3] = np.eye(3)
        R[6 * n:6 * n + 3, 3:6] = -skew(d)
        R[6 * n + 3:6 * n + 6, 3:6] = np.eye(3)
    return R


def mass_properties(st: Structure, M):
    R0 = rigid_modes(st, np.zeros(3))
    mrr = R0.T @ M @ R0
    m = mrr[0, 0]
    # first moments: mrr[0:3, 3:6] = -m [cg x]
    sk = -mrr[0:3, 3:6] / m
    cg = np.array([sk[2, 1], sk[0, 2], sk[1, 0]])
    R = rigid_modes(st, cg)
    j = (R.T @ M @ R)[3:6, 3:6]
    return m, cg, j


def wing_mac_le_x(x_le0):
    """Station (m aft of the nose) of the MAC leading edge."""
    return x_le0 + WG["y_mac"] * WG["tan_le"]


CG_MAC_FRACTION = 0.30  # CG (= aero reference point) at 30 % MAC (mid-range cruise CG)
H_AC_WB = 0.25  # wing-body aerodynamic centre (fraction of MAC); the fuselage shift is in Cma_fus


def place_wing():
    """Secant iteration on the wing apex station so that the CG is at CG_MAC_FRACTION."""
    def resid(x_le0):
        st = build_structure(x_le0)
        _, M, _, _, _ = assemble(st)
        _, cg, _ = mass_properties(st, M)
        return (-cg[0]) - (wing_mac_le_x(x_le0) + CG_MAC_FRACTION * WG["mac"])

    x0, x1 = 22.0, 24.0
    r0, r1 = resid(x0), resid(x1)
    for _ in range(30):
        x2 = x1 - r1 * (x1 - x0) / (r1 - r0)
        x0, r0, x1 = x1, r1, x2
        r1 = resid(x1)
        if abs(r1) < 1e-10:
            break
    require(abs(r1) < 1e-8, f"CG placement did not converge ({r1})")
    return x1


# ---------------------------------------------------------------------------------------------
# Eigen solution with exact symmetric / antisymmetric split
# ---------------------------------------------------------------------------------------------

MIRROR_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])  # (ux, uy, uz, tx, ty, tz) mirrored


def symmetry_bases(st, masters, col):
    nm = 6 * len(masters)
    sym, anti = [], []
    done = set()
    for n in masters:
        if n in done:
            continue
        m = st.mirror[n]
        require(m in col, "mirror of a master node must be a master node")
        if m == n:
            for k in range(6):
                v = np.zeros(nm)
                v[6 * col[n] + k] = 1.0
                (sym if MIRROR_SIGN[k] > 0 else anti).append(v)
            done.add(n)
        else:
            for k in range(6):
                vs = np.zeros(nm)
                va = np.zeros(nm)
                vs[6 * col[n] + k] = 1 / math.sqrt(2)
                vs[6 * col[m] + k] = MIRROR_SIGN[k] / math.sqrt(2)
                va[6 * col[n] + k] = 1 / math.sqrt(2)
                va[6 * col[m] + k] = -MIRROR_SIGN[k] / math.sqrt(2)
                sym.append(vs)
                anti.append(va)
            done.update((n, m))
    return np.array(sym).T, np.array(anti).T


def solve_modes(st):
    K, M, G, masters, col = assemble(st)
    Kr, Mr = G.T @ K @ G, G.T @ M @ G
    Bs, Ba = symmetry_bases(st, masters, col)
    out = []
    for tag, B in (("sym", Bs), ("anti", Ba)):
        k, m = B.T @ Kr @ B, B.T @ Mr @ B
        Lc = np.linalg.cholesky(m)
        Li = np.linalg.inv(Lc)
        a = Li @ k @ Li.T
        a = 0.5 * (a + a.T)
        w2, y = np.linalg.eigh(a)
        phi = Li.T @ y
        n_rigid = int(np.sum(w2 < (2 * math.pi * 0.05) ** 2))
        require(n_rigid == 3, f"{tag}: expected 3 rigid-body modes, found {n_rigid}")
        for i in range(3, len(w2)):
            f = math.sqrt(max(w2[i], 0.0)) / (2 * math.pi)
            if f > 12.0:
                break
            out.append(dict(sym=tag, freq=f, full=G @ (B @ phi[:, i])))
    out.sort(key=lambda d: d["freq"])
    return out, K, M


# ---------------------------------------------------------------------------------------------
# Beam interpolation: motion of any point rigidly attached to a beam section
# ---------------------------------------------------------------------------------------------


def section_motion(st, member, station_fn, target, q_full):
    """Translation and rotation (construction frame) at point `target` rigidly attached to the
    section of `member` (ordered node list) at the station station_fn(target). Cubic Hermite
    interpolation of the element's bending, linear interpolation of axial motion and torsion."""
    nodes = st.member_nodes[member]
    s_t = station_fn(target)
    svals = [station_fn(st.pos[n]) for n in nodes]
    if svals[-1] < svals[0]:
        svals = [-v for v in svals]
        s_t = -s_t
    k = int(np.searchsorted(svals, s_t)) - 1
    k = min(max(k, 0), len(nodes) - 2)
    a, b = nodes[k], nodes[k + 1]
    xi = (s_t - svals[k]) / (svals[k + 1] - svals[k])
    xi = min(max(xi, 0.0), 1.0)
    lam, L = local_axes(st.pos[a], st.pos[b], _e3ref_of(st, a, b))
    T = elem_transform(lam)
    ql = T @ np.concatenate([q_full[6 * a:6 * a + 6], q_full[6 * b:6 * b + 6]])
    n1 = 1 - 3 * xi**2 + 2 * xi**3
    n2 = xi - 2 * xi**2 + xi**3
    n3 = 3 * xi**2 - 2 * xi**3
    n4 = -(xi**2) + xi**3
    d1 = (-6 * xi + 6 * xi**2) / L
    d2 = (1 - 4 * xi + 3 * xi**2)
    d3 = (6 * xi - 6 * xi**2) / L
    d4 = (-2 * xi + 3 * xi**2)
    u = (1 - xi) * ql[0] + xi * ql[6]
    v = n1 * ql[1] + n2 * L * ql[5] + n3 * ql[7] + n4 * L * ql[11]
    w = n1 * ql[2] - n2 * L * ql[4] + n3 * ql[8] - n4 * L * ql[10]
    tx = (1 - xi) * ql[3] + xi * ql[9]
    tz = d1 * ql[1] + d2 * ql[5] + d3 * ql[7] + d4 * ql[11]
    ty = -(d1 * ql[2] - d2 * ql[4] + d3 * ql[8] - d4 * ql[10])
    p_sec = st.pos[a] + xi * (st.pos[b] - st.pos[a])
    tr = lam.T @ np.array([u, v, w])
    rot = lam.T @ np.array([tx, ty, tz])
    d = np.asarray(target, float) - p_sec
    return tr + np.cross(rot, d), rot


def _e3ref_of(st, a, b):
    for e in st.elems:
        if (e["n1"], e["n2"]) == (a, b):
            return e["e3ref"]
    raise KeyError((a, b))


def strain_energy_split(st, q_full):
    """Strain energy per (member, part)."""
    out = {}
    for e in st.elems:
        ql = e["T"] @ q_full[e["idx"]]
        for part in ("axial", "torsion", "bend_y", "bend_z"):
            kp = beam_k_local(e["L"], e["EA"], e["GJ"], e["EIy"], e["EIz"], part)
            key = (e["member"], part)
            out[key] = out.get(key, 0.0) + 0.5 * ql @ kp @ ql
    return out


# =============================================================================================
# 4. Modes: selection, naming, normalisation, shapes at the named points
# =============================================================================================

N_SYM_KEEP = 5
N_ANTI_KEEP = 4

LABELS = {
    ("wing", "bend_y"): "wing_bending", ("wing", "bend_z"): "wing_inplane",
    ("wing", "torsion"): "wing_torsion", ("wing", "axial"): "wing_axial",
    ("fuselage", "bend_y"): "fuselage_vertical", ("fuselage", "bend_z"): "fuselage_lateral",
    ("fuselage", "torsion"): "fuselage_torsion", ("fuselage", "axial"): "fuselage_axial",
    ("htail", "bend_y"): "htail_bending", ("htail", "bend_z"): "htail_inplane",
    ("htail", "torsion"): "htail_torsion", ("htail", "axial"): "htail_axial",
    ("vtail", "bend_y"): "fin_bending", ("vtail", "bend_z"): "fin_inplane",
    ("vtail", "torsion"): "fin_torsion", ("vtail", "axial"): "fin_axial",
}


def select_modes(st, modes, M, cg):
    """Keep the lowest N_SYM_KEEP symmetric and N_ANTI_KEEP antisymmetric elastic modes, name
    them after their dominant strain energy, normalise (largest nodal translation 1 m, positive
    on the right half) and check the mean-axes conditions."""
    counters = {}
    kept = []
    n_s = n_a = 0
    R = rigid_modes(st, cg)
    for md in modes:
        if md["sym"] == "sym":
            if n_s >= N_SYM_KEEP:
                continue
            n_s += 1
        else:
            if n_a >= N_ANTI_KEEP:
                continue
            n_a += 1
        q = md["full"].copy()
        se = strain_energy_split(st, q)
        tot = sum(se.values())
        key = max(se, key=se.get)
        label = LABELS[key]
        ck = (md["sym"], label)
        counters[ck] = counters.get(ck, 0) + 1
        name = f"{md['sym']}_{label}_{counters[ck]}"
        # normalisation
        tr = q.reshape(-1, 6)[:, :3]
        scale = np.max(np.abs(tr))
        right = [n for n in range(len(st.pos)) if st.pos[n][1] >= -1e-9]
        trr = tr[right]
        i, k = np.unravel_index(np.argmax(np.abs(trr)), trr.shape)
        sign = 1.0 if trr[i, k] > 0 else -1.0
        q = q * (sign / scale)
        gm = q @ M @ q
        # mean axes: no net momentum or angular momentum about the CG
        resid = R.T @ M @ q
        require(np.max(np.abs(resid[:3])) < 1e-7 * gm and np.max(np.abs(resid[3:])) < 1e-6 * gm,
                f"mode {name} violates the mean-axes conditions: {resid}")
        fractions = {LABELS[k2]: v / tot for k2, v in se.items() if v / tot > 0.05}
        kept.append(dict(name=name, sym=md["sym"], freq=md["freq"], full=q, gm=gm,
                         energy=dict(sorted(fractions.items(), key=lambda kv: -kv[1]))))
    return kept


def point_definitions(st, cg):
    """Named points: construction-frame position and how their shapes are found."""
    s_w = WG["s"]
    tip = st.member_nodes["wing_right"][-1]
    x_tail = HT["x_apex"] + HG["y_mac"] * HG["tan_le"] + 0.25 * HG["mac"]
    pts = {
        "cg_point": dict(pos=cg.copy(), kind="fuselage"),
        "cockpit": dict(pos=np.array([-4.5, 0.0, -1.0]), kind="fuselage"),
        "nose_boom": dict(pos=np.array([3.0, 0.0, 0.0]), kind="fuselage"),
        "tail": dict(pos=np.array([-x_tail, 0.0, HT["z_root"]]), kind="fuselage"),
        "wing_tip_right": dict(pos=st.pos[tip].copy(), kind="wing_right"),
        "wing_tip_left": dict(pos=st.pos[tip].copy() * np.array([1, -1, 1]), kind="mirror",
                              of="wing_tip_right"),
    }
    for name, y in ENGINE_Y.items():
        p = engine_cg(st.x_le0, y)
        pts[name] = dict(pos=np.array([p[0], 0.0, p[2]]), kind="engine_pair", right=p)
    for name, g in mass_groups(st).items():
        if g["mirror_of"]:
            pts[name] = dict(pos=g["pos"], kind="mirror", of=g["mirror_of"], mass=g["mass"])
        else:
            pts[name] = dict(pos=g["pos"], kind="group", nodes=g["nodes"], mass=g["mass"])
    return dict(sorted(pts.items()))


# ---------------------------------------------------------------------------------------------
# Lumped masses for the loads model (force summation at the monitoring stations)
# ---------------------------------------------------------------------------------------------

MID_WING_FRACTION = 0.5  # the mid-wing station: the wing node nearest half the semispan
FUS_NOSE_END = 16.0  # m aft of the nose: end of the nose group
FUS_TAIL_START = 50.0  # m aft of the nose: start of the tail-cone group
WING_GROUP_BREAKS = (8.0, None, 23.0)  # span stations (m) of the group breaks; None = mid wing


def mid_wing_y(st):
    """Span station (m) of the mid-wing station: the right-wing node nearest half the semispan."""
    ys = [st.pos[n][1] for n in st.member_nodes["wing_right"]]
    return min(ys, key=lambda y: abs(y - MID_WING_FRACTION * WG["s"]))


def fuselage_cut_xs(st):
    """Station (m aft of the nose) of the fuselage cut at the wing: halfway between the
    fuselage node at the wing's elastic-axis root and the next node aft."""
    xs = sorted(-st.pos[n][0] for n in st.member_nodes["fuselage"])
    k = int(np.argmin([abs(x - st.x_ea_root) for x in xs]))
    return 0.5 * (xs[k] + xs[k + 1])


def node_mass(st, n):
    """Translational mass and centre of mass (construction frame) of node n's 6x6 mass matrix
    (point masses attached with offsets d give M[0:3, 3:6] = -[m d x])."""
    mm = st.mass[n]
    m = mm[0, 0]
    if m <= 0.0:
        return 0.0, st.pos[n].copy()
    sk = -mm[0:3, 3:6]
    first = np.array([sk[2, 1], sk[0, 2], sk[1, 0]])
    return m, st.pos[n] + first / m


def mass_groups(st):
    """Partition of the beam model's nodes into lumped masses: name -> nodes, mass, centre of
    mass (relative to nothing: construction frame) and, for left-side groups, the right-side
    group they mirror. Breaks at the monitoring stations' cuts, so that every lumped mass lies
    wholly on one side of every cut: the 1 g loads of the stations are then exact for the
    beam model's mass distribution (a cut node's mass counts inboard / forward)."""
    y_mid = mid_wing_y(st)
    xs_cut = fuselage_cut_xs(st)
    groups = {}

    def add(name, nodes, mirror_of=None):
        ms = [node_mass(st, n) for n in nodes]
        m = sum(a for a, _ in ms)
        require(m > 0.0, f"lumped mass {name} is empty")
        c = sum(a * p for a, p in ms) / m
        groups[name] = dict(nodes=list(nodes), mass=m, pos=c, mirror_of=mirror_of)

    fus = st.member_nodes["fuselage"]
    xs = lambda n: -st.pos[n][0]
    add("mass_fus_nose", [n for n in fus if xs(n) < FUS_NOSE_END])
    add("mass_fus_fwd", [n for n in fus if FUS_NOSE_END <= xs(n) < xs_cut])
    add("mass_fus_aft", [n for n in fus if xs_cut <= xs(n) < FUS_TAIL_START])
    add("mass_fus_tail", [n for n in fus if xs(n) >= FUS_TAIL_START])
    wr, wl = st.member_nodes["wing_right"], st.member_nodes["wing_left"]
    add("mass_wing_centre", [wr[0]] + [n for n in wr[1:] + wl[1:] if abs(st.pos[n][1]) <= FUS_R + 1e-9])
    breaks = [FUS_R] + [y_mid if b is None else b for b in WING_GROUP_BREAKS] + [WG["s"] + 1.0]
    for i, (lo, hi) in enumerate(zip(breaks[:-1], breaks[1:]), start=1):
        for side, nodes in (("r", wr[1:]), ("l", wl[1:])):
            sel = [n for n in nodes if lo + 1e-9 < abs(st.pos[n][1]) <= hi + 1e-9]
            add(f"mass_wing_{side}_{i}", sel, None if side == "r" else f"mass_wing_r_{i}")
    hr, hl = st.member_nodes["htail_right"], st.member_nodes["htail_left"]
    add("mass_htp_centre", [hr[0]])
    half = 0.5 * HG["s"]
    for i, (lo, hi) in enumerate(((0.0, half), (half, HG["s"] + 1.0)), start=1):
        for side, nodes in (("r", hr[1:]), ("l", hl[1:])):
            sel = [n for n in nodes if lo + 1e-9 < abs(st.pos[n][1]) <= hi + 1e-9]
            add(f"mass_htp_{side}_{i}", sel, None if side == "r" else f"mass_htp_r_{i}")
    vn = st.member_nodes["vtail"]
    zroot = st.pos[vn[0]][2]
    add("mass_fin_1", [n for n in vn if zroot - st.pos[n][2] <= 0.5 * VG["s"] + 1e-9])
    add("mass_fin_2", [n for n in vn if zroot - st.pos[n][2] > 0.5 * VG["s"] + 1e-9])
    # a partition of all nodes, with the model's mass; the left groups mirror the right ones
    used = sorted(n for g in groups.values() for n in g["nodes"])
    require(used == list(range(len(st.pos))), "lumped masses: the groups must partition the nodes")
    total = sum(g["mass"] for g in groups.values())
    require(abs(total - MASS_TOTAL) < 1e-9 * MASS_TOTAL, f"lumped masses sum to {total} kg")
    for g in groups.values():
        if g["mirror_of"]:
            r = groups[g["mirror_of"]]
            require(abs(g["mass"] - r["mass"]) < 1e-9 * r["mass"]
                    and np.max(np.abs(g["pos"] - r["pos"] * MIRROR_SIGN[:3])) < 1e-9,
                    f"{g['mirror_of']} and its mirror differ")
    return groups


def group_shape(st, nodes, q):
    """Translation and rotation of a lumped mass in mode q: the mass-weighted means of its
    nodes (translation from the nodes' 6x6 mass matrices, so that m_g phi_g is the group's
    share of the modal momentum and the inertial force of the elastic motion is exact)."""
    m = sum(st.mass[n][0, 0] for n in nodes)
    tr = sum(st.mass[n][0:3, :] @ q[6 * n:6 * n + 6] for n in nodes) / m
    rot = sum(st.mass[n][0, 0] * q[6 * n + 3:6 * n + 6] for n in nodes) / m
    return tr, rot


def point_shape(st, pt, q, sym, pts):
    """Translation and rotation of a named point in mode q (exact symmetry enforced)."""
    if pt["kind"] == "fuselage":
        tr, rot = section_motion(st, "fuselage", lambda p: -p[0], pt["pos"], q)
        if sym == "sym":
            tr[1] = 0.0; rot[0] = 0.0; rot[2] = 0.0
        else:
            tr[0] = 0.0; tr[2] = 0.0; rot[1] = 0.0
        return tr, rot
    if pt["kind"] == "wing_right":
        return section_motion(st, "wing_right", lambda p: p[1], pt["pos"], q)
    if pt["kind"] == "group":
        tr, rot = group_shape(st, pt["nodes"], q)
        if pt["pos"][1] == 0.0 or abs(pt["pos"][1]) < 1e-9:  # on the plane of symmetry
            if sym == "sym":
                tr[1] = 0.0; rot[0] = 0.0; rot[2] = 0.0
            else:
                tr[0] = 0.0; tr[2] = 0.0; rot[1] = 0.0
        return tr, rot
    if pt["kind"] == "mirror":
        tr, rot = point_shape(st, pts[pt["of"]], q, sym, pts)
        s = 1.0 if sym == "sym" else -1.0
        return s * tr * MIRROR_SIGN[:3], s * rot * MIRROR_SIGN[3:]
    if pt["kind"] == "engine_pair":
        # A symmetric engine pair acts at the centre-plane point (x, 0, z) of the right engine:
        # its net thrust does work only on symmetric modes, through the right engine's
        # x/z translation and pitch rotation (the y translations and the x/z rotations of the
        # two engines cancel). Antisymmetric modes get zero shape here.
        if sym == "anti":
            return np.zeros(3), np.zeros(3)
        tr, rot = section_motion(st, "wing_right", lambda p: p[1], pt["right"], q)
        return np.array([tr[0], 0.0, tr[2]]), np.array([0.0, rot[1], 0.0])
    raise ValueError(pt["kind"])


def clean_vec(v, tol=1e-9):
    return [0.0 if abs(x) < tol else float(x) for x in v]


# =============================================================================================
# 5. Aerodynamics: handbook lift slopes, strip model (wing, horizontal and vertical tail)
# =============================================================================================

KAPPA = 0.95  # section lift slope / (2 pi / beta)


def cla_datcom(aspect, mach, tan_half_chord_sweep, kappa=KAPPA):
    """Subsonic lift-curve slope per rad: DATCOM Sect. 4.1.3.2 (Helmbold-Polhamus form), as
    given in Raymer, Aircraft Design: A Conceptual Approach, ch. 12."""
    beta2 = 1.0 - mach * mach
    return 2 * math.pi * aspect / (2 + math.sqrt(4 + aspect**2 * beta2 / kappa**2
                                                 * (1 + tan_half_chord_sweep**2 / beta2)))


def schrenk_chord(g, eta):
    """Schrenk's approximation (NACA TM 948): load ~ mean of the trapezoidal chord and the
    elliptic chord of the same area."""
    c_ell = 4 * (g["cr"] + g["ct"]) * g["s"] / (math.pi * 2 * g["s"]) * math.sqrt(max(0.0, 1 - eta * eta))
    return 0.5 * (chord_at(g, eta) + c_ell)


class Strip:
    pass


def build_strips(st, cg, mach, alpha0, cl_trim_wing):
    """Strips on the exposed wing, horizontal tail and fin (points in the construction frame
    r_*_c and relative to the CG r_*)."""
    strips = []
    v_hat = np.array([math.cos(alpha0), 0.0, math.sin(alpha0)])  # direction of flight, body

    def add_surface(kind, g, eta0, n, point_fn, normal, member, station_fn, weight):
        edges = np.linspace(eta0, 1.0, n + 1)
        for a, b in zip(edges[:-1], edges[1:]):
            eta = 0.5 * (a + b)
            sp = Strip()
            sp.kind = kind
            sp.eta = eta
            sp.width = (b - a) * g["s"]  # along the span coordinate (y, or height for the fin)
            sp.chord = chord_at(g, eta)
            sp.csch = schrenk_chord(g, eta)
            sp.weight = weight
            sp.r_q_c = point_fn(eta, 0.25)
            sp.r_t_c = point_fn(eta, 0.75)
            sp.r_q = sp.r_q_c - cg
            sp.r_t = sp.r_t_c - cg
            sp.n = np.asarray(normal, float)
            nl = sp.n - np.dot(sp.n, v_hat) * v_hat
            sp.n_lift = nl / np.linalg.norm(nl)
            sp.member = member
            sp.station_fn = station_fn
            strips.append(sp)

    x0 = st.x_le0
    sw = WG["s"]

    def wing_pt(side):
        def f(eta, frac):
            y = eta * sw
            c = chord_at(WG, eta)
            x_s = x0 + y * WG["tan_le"] + frac * c
            return np.array([-x_s, side * y, WING["z_root"] - y * math.tan(WING["dihedral"])])
        return f

    def ht_pt(side):
        def f(eta, frac):
            y = eta * HG["s"]
            c = chord_at(HG, eta)
            x_s = HT["x_apex"] + y * HG["tan_le"] + frac * c
            return np.array([-x_s, side * y, HT["z_root"] - y * math.tan(HT["dihedral"])])
        return f

    def vt_pt(eta, frac):
        zh = eta * VG["s"]
        c = chord_at(VG, eta)
        x_s = VT["x_apex"] + zh * VG["tan_le"] + frac * c
        return np.array([-x_s, 0.0, VT["z_root"] - zh])

    gam, gh = WING["dihedral"], HT["dihedral"]
    eta_w0 = FUS_R / sw
    eta_h0 = 1.0 / HG["s"]
    add_surface("wing_right", WG, eta_w0, 36, wing_pt(1), [0, -math.sin(gam), -math.cos(gam)],
                "wing_right", lambda p: p[1], 1.0)
    add_surface("wing_left", WG, eta_w0, 36, wing_pt(-1), [0, math.sin(gam), -math.cos(gam)],
                "wing_left", lambda p: p[1], 1.0)
    add_surface("htail_right", HG, eta_h0, 12, ht_pt(1), [0, -math.sin(gh), -math.cos(gh)],
                "htail_right", lambda p: p[1], HT["eta"])
    add_surface("htail_left", HG, eta_h0, 12, ht_pt(-1), [0, math.sin(gh), -math.cos(gh)],
                "htail_left", lambda p: p[1], HT["eta"])
    add_surface("fin", VG, 0.0, 12, vt_pt, [0, 1, 0], "vtail", lambda p: -p[2], 1.0)

    # lift slopes (per rad, per unit Schrenk area) calibrated to the handbook 3-D values
    tan_half = lambda g: tan_sweep(g, 0.5)
    cla_w = cla_datcom(WG["A"], mach, tan_half(WG))
    s_exp = 2 * gauss_integrate(lambda y: chord_at(WG, y / sw), FUS_R, sw)
    f_fus = min(1.07 * (1 + FUS_D / WING["b"]) ** 2 * s_exp / WING["S"], 0.98)
    cla_wb = cla_w * f_fus
    cla_h = cla_datcom(HG["A"], mach, tan_half(HG))
    a_eff_v = 1.55 * VG["A"] / 2  # VG is the fin doubled: geometric fin aspect = A/2
    cla_v = cla_datcom(a_eff_v, mach, tan_half(VG))
    for kind, cla, sref in (("wing", cla_wb, WING["S"]), ("htail", cla_h, HT["S"]), ("fin", cla_v, VT["S"])):
        group = [s for s in strips if s.kind.startswith(kind)]
        area = sum(s.csch * s.width for s in group)
        for s in group:
            s.a = cla * sref / area  # so that sum(a csch width) = CLa * S_ref of the surface
    aero = dict(cla_w=cla_w, cla_wb=cla_wb, f_fus=f_fus, s_exp=s_exp, cla_h=cla_h, cla_v=cla_v,
                a_eff_v=a_eff_v)
    # spanwise trim loading of the wing (per unit span, divided by qbar): Schrenk shape
    wing = [s for s in strips if s.kind.startswith("wing")]
    area = sum(s.csch * s.width for s in wing)
    for s in wing:
        s.lift_trim = cl_trim_wing * WING["S"] * s.csch / area  # (cl c) at trim, m
    y_mid = mid_wing_y(st)
    for sp in strips:
        sp.zone = zone_of_strip(sp, y_mid)
    return strips, aero


ZONES = ["wing_in_r", "wing_out_r", "wing_in_l", "wing_out_l", "htp_r", "htp_l", "fin"]


def zone_of_strip(sp, y_mid):
    """The aerodynamic zone of a strip: the wing inboard / outboard of the mid-wing station (by
    the strip's centre), each horizontal-tail half, the fin."""
    if sp.kind.startswith("wing"):
        side = sp.kind.split("_")[1][0]
        return f"wing_{'in' if sp.eta * WG['s'] <= y_mid else 'out'}_{side}"
    if sp.kind.startswith("htail"):
        return f"htp_{sp.kind.split('_')[1][0]}"
    return "fin"


def strip_delta_alpha(sp, col, b_ref, surfaces, downwash, sidewash):
    """Local angle-of-attack change of strip `sp` per unit rigid/control input `col` (A0)."""
    n = sp.n
    if col == "alpha":
        da = math.sin(ALPHA_REF) * n[0] - math.cos(ALPHA_REF) * n[2]
        return da * (1 - downwash if sp.kind.startswith("htail") else 1.0)
    if col == "beta":
        return -n[1] * (sidewash if sp.kind == "fin" else 1.0)
    if col in ("p_nd", "q_nd", "r_nd"):
        e = np.zeros(3)
        e["pqr".index(col[0])] = 1.0
        return -np.dot(np.cross(e, sp.r_t), n) / b_ref
    if col == "incidence":  # unit incidence of the horizontal tail (no downwash factor)
        return 1.0 if sp.kind.startswith("htail") else 0.0
    if col in surfaces:
        sf = surfaces[col]
        if sp.kind not in sf["strips"]:
            return 0.0
        lo, hi = sf["span"]
        if not (lo <= sp.eta <= hi):
            return 0.0
        return sf["tau"] * sf["strips"][sp.kind]
    raise KeyError(col)


def gust_delta_alpha(sp, col, downwash, sidewash):
    """Local angle-of-attack change of strip `sp` per unit gust angle of column `col`.

    A vertical gust of angle alpha_g = -w_g,z/V changes the air-relative velocity by
    V alpha_g along body z (unlike alpha, which turns the whole velocity), so the strip with
    normal n sees -n_z alpha_g; a lateral gust beta_g = -w_g,y/V gives -n_y beta_g. Only the
    strips of the column's zone are loaded. The horizontal tail's vertical gust carries the
    (1 - d eps/d alpha) factor of the wing's downwash and the fin's lateral gust the sidewash
    factor, as the alpha and beta columns do: the wing's downwash of its own gust lift is
    convected to the tail in the time the tail takes to reach the gust, so it arrives with the
    tail's delayed gust (the quasi-steady approximation); with these factors a uniform gust
    acts on every strip as a change of alpha (or beta) does."""
    kind, _, zone = col.partition(".")
    if sp.zone != zone:
        return 0.0
    n = sp.n
    if kind == "gust_w":
        return -n[2] * (1 - downwash if sp.kind.startswith("htail") else 1.0)
    if kind == "gust_v":
        return -n[1] * (sidewash if sp.kind == "fin" else 1.0)
    raise KeyError(col)


def flap_effectiveness(chord_ratio):
    """Thin-airfoil flap effectiveness d(alpha)/d(delta) with an empirical 0.8 viscous factor."""
    th = math.acos(2 * chord_ratio - 1)
    return 0.8 * (1 - (th - math.sin(th)) / math.pi)


ALPHA_REF = 0.0  # set to the trim alpha before the strips are used


def strip_shapes(st, strips, modes):
    """For every strip and kept mode: translation at the quarter- and three-quarter-chord points
    and the rotation of the section (construction frame)."""
    for sp in strips:
        sp.phi_q, sp.phi_t, sp.theta = [], [], []
        for md in modes:
            tq, rq = section_motion(st, sp.member, sp.station_fn, sp.r_q_c, md["full"])
            tt, _ = section_motion(st, sp.member, sp.station_fn, sp.r_t_c, md["full"])
            sp.phi_q.append(tq)
            sp.phi_t.append(tt)
            sp.theta.append(rq)


def k_antisymmetric(aspect):
    """Lifting-line ratio of the lift slope under antisymmetric (rolling) loading to that under
    symmetric loading, (A + 2) / (A + 4) (elliptic-wing result, a0 = 2 pi)."""
    return (aspect + 2) / (aspect + 4)


def strip_matrices(strips, rows, cols, modes, b_ref, surfaces, downwash, sidewash, v_hat,
                   kinds=None, anti_cols=(), zone=None):
    """Strip-theory quasi-steady matrices A0, A1 (rows x cols), Q = qbar (A0 xi + b/V A1 xi').

    Circulatory lift of a strip: qbar a c_schrenk dy * dalpha along the lift direction (normal
    to the flight direction), acting at the quarter chord; dalpha is evaluated at the
    three-quarter chord (Pistolesi / Weissinger quasi-steady rule). Non-circulatory (Theodorsen)
    pitch-rate lift pi rho b^2 V theta' at the three-quarter chord is added to A1. Columns in
    `anti_cols` load the wing and the horizontal tail antisymmetrically; their circulatory lift
    is reduced by the lifting-line factor k_antisymmetric. `zone` keeps only the strips of one
    aerodynamic zone. Gust columns `gust_w.ZONE` (alpha_g = -w_g,z/V) and `gust_v.ZONE`
    (beta_g = -w_g,y/V) load the strips of their zone only (see gust_delta_alpha); they take A0
    only (the time domain has no gust rates)."""
    k_anti = {"wing": k_antisymmetric(WG["A"]), "htail": k_antisymmetric(HG["A"]), "fin": 1.0}
    A0 = np.zeros((len(rows), len(cols)))
    A1 = np.zeros((len(rows), len(cols)))
    mode_index = {m["name"]: i for i, m in enumerate(modes)}

    def proj(sp, r, phis, f):
        out = np.zeros(len(rows))
        for i, row in enumerate(rows):
            if row in ("fx", "fy", "fz"):
                out[i] = f["xyz".index(row[1])]
            elif row in ("mx", "my", "mz"):
                out[i] = np.cross(r, f)["xyz".index(row[1])]
            else:
                out[i] = np.dot(phis[mode_index[row]], f)
        return out

    for sp in strips:
        if kinds is not None and not any(sp.kind.startswith(k) for k in kinds):
            continue
        if zone is not None and sp.zone != zone:
            continue
        lift_sym = sp.a * sp.csch * sp.width * sp.weight  # per qbar per rad
        lift_anti = lift_sym * k_anti[sp.kind.split("_")[0]]
        pq = proj(sp, sp.r_q, getattr(sp, "phi_q", None), sp.n_lift)
        pt = proj(sp, sp.r_t, getattr(sp, "phi_t", None), sp.n_lift)
        for j, col in enumerate(cols):
            lift = lift_anti if col in anti_cols else lift_sym
            if col in mode_index:
                k = mode_index[col]
                da0 = -np.dot(v_hat, np.cross(sp.theta[k], sp.n))
                da1 = -np.dot(sp.phi_t[k], sp.n) / b_ref
                A0[:, j] += lift * da0 * pq
                A1[:, j] += lift * da1 * pq
                bs = 0.5 * sp.chord
                A1[:, j] += 2 * math.pi * bs * bs * sp.width * sp.weight / b_ref * da0 * pt
            elif col.startswith("gust_"):
                A0[:, j] += lift * gust_delta_alpha(sp, col, downwash, sidewash) * pq
            else:
                A0[:, j] += lift * strip_delta_alpha(sp, col, b_ref, surfaces, downwash, sidewash) * pq
    return A0, A1


RIGID_ROWS = ["fx", "fy", "fz", "mx", "my", "mz"]
RIGID_COLS = ["alpha", "beta", "p_nd", "q_nd", "r_nd"]
SURFACE_NAMES = ["elevator", "aileron", "rudder"]
SYM_ROWS = {"fx", "fz", "my"}
SYM_COLS = {"alpha", "q_nd", "elevator"}


def surface_defs():
    return {
        "elevator": dict(span=ELEVATOR["span"], tau=flap_effectiveness(ELEVATOR["chord_ratio"]),
                         strips={"htail_right": 1.0, "htail_left": 1.0}),
        # positive aileron: right aileron trailing edge up, left down -> right wing down (Cl > 0)
        "aileron": dict(span=AILERON["span"], tau=flap_effectiveness(AILERON["chord_ratio"]),
                        strips={"wing_right": -1.0, "wing_left": 1.0}),
        # positive rudder: trailing edge to the left -> side force to the right, nose left
        "rudder": dict(span=RUDDER["span"], tau=flap_effectiveness(RUDDER["chord_ratio"]),
                       strips={"fin": 1.0}),
    }


# =============================================================================================
# 6. Rigid aerodynamic coefficients
# =============================================================================================

# Boeing 747 reference values for the plausibility cross-check.
# Longitudinal: Heffley & Jewell, NASA CR-2144 (1972), as tabulated by Caughey, "Introduction to
# Aircraft Stability and Control", Cornell M&AE 5070 course notes, Sect. 5.4, Table 5.3 (p. 101),
# condition 9 (h = 40,000 ft, M = 0.8).
B747_LON = dict(CLa=4.92, Cma=-1.033, CLad=5.91, Cmad=-6.41, CLq=6.00, Cmq=-24.0, CLde=0.367,
                Cmde=-1.45)
# Lateral: Nelson, Flight Stability and Automatic Control, 2nd ed., App. B, Boeing 747 at
# h = 40,000 ft, M = 0.9 (values as transcribed in public course code; aileron sign convention
# of the source: positive Cl_da).
B747_LAT = dict(CYb=-0.96, Clb=-0.221, Cnb=0.150, Clp=-0.45, Cnp=-0.121, Clr=0.101, Cnr=-0.30,
                Clda=0.0461, Cnda=0.0064, CYdr=0.175, Cldr=0.007, Cndr=-0.109)
# 747 mass data for Roskam's radii of gyration: W = 636,636 lb; Ix, Iy, Iz = 18.2, 33.1,
# 49.7 x 10^6 slug ft^2 (NASA CR-2144; Iy confirmed in Caughey Table 5.3); b = 195.68 ft,
# length 231.8 ft.
B747_MASS = dict(W_lb=636_636.0, Ix=18.2e6, Iy=33.1e6, Iz=49.7e6, b_ft=195.68, L_ft=231.8)

K_F_PERKINS_HAGE = 0.010  # fuselage factor (per deg) for the wing c/4 root at 38 % length
CFE_CIVIL_TRANSPORT = 0.0030  # Raymer, equivalent skin-friction coefficient, civil transports
KORN_KAPPA = 0.95  # supercritical sections
ELEVATOR_TRIM_TARGET = -0.5 * DEG


def oswald_e(aspect):
    """Raymer's estimate for (nearly) straight wings: e = 1.78 (1 - 0.045 A^0.68) - 0.64."""
    return 1.78 * (1 - 0.045 * aspect**0.68) - 0.64


def wetted_area():
    lam = FUS_L / FUS_D
    s_fus = math.pi * FUS_D * FUS_L * (1 - 2 / lam) ** (2 / 3) * (1 + 1 / lam**2)  # Torenbeek
    s_exp_w = 2 * gauss_integrate(lambda y: chord_at(WG, y / WG["s"]), FUS_R, WG["s"])
    s_wing = 2 * s_exp_w * (1 + 0.2 * WING["t_c"])
    s_ht = 2 * 0.9 * HT["S"] * 1.02
    s_vt = 2 * VT["S"] * 1.02
    s_nac = 4 * math.pi * 2.3 * 4.8
    return dict(fuselage=s_fus, wing=s_wing, htail=s_ht, vtail=s_vt, nacelles=s_nac)


def wave_drag(mach, cl):
    """Korn's drag-divergence Mach number and Lock's fourth-power law (as in Gur, Mason &
    Schetz, J. Aircraft 47(6), 2010): M_crit = M_dd - (0.1/80)^(1/3),
    dCD = 20 (M - M_crit)^4 above M_crit."""
    cs = math.cos(WING["sweep_c4"])
    m_dd = KORN_KAPPA / cs - WING["t_c"] / cs**2 - cl / (10 * cs**3)
    m_cr = m_dd - (0.1 / 80) ** (1 / 3)
    return (20 * (mach - m_cr) ** 4 if mach > m_cr else 0.0), m_dd, m_cr


def thrust_ratio(h, mach):
    """Max-thrust ratio T/T0 = sigma^s (1 - 0.4 M): density lapse in Howe's form with s = 0.7 in
    the troposphere and s = 1 above the tropopause (11 km), times a linear ram-drag lapse
    (1 - 0.4 M), our assumption for a BPR ~ 6 turbofan at max-climb rating."""
    sigma = atmosphere(h)[0] / RHO0
    if h <= 11_000.0:
        lapse = sigma**0.7
    else:
        s11 = atmosphere(11_000.0)[0] / RHO0
        lapse = s11**0.7 * (sigma / s11)
    return lapse * (1 - 0.4 * mach)


def derive_coefficients(st, cg, strips, aero, flight, i_h):
    """Whole-aircraft coefficients about the CG (= aero reference point) at the default Mach.
    Returns a dict of derivatives per rad and per nondimensional rate (p_hat = p b / 2V etc.)."""
    S, c, b = WING["S"], WG["mac"], WING["b"]
    b_ref = c / 2
    a0 = flight["alpha"]
    v_hat = np.array([math.cos(a0), 0.0, math.sin(a0)])
    lift_dir = np.array([math.sin(a0), 0.0, -math.cos(a0)])
    surf = surface_defs()
    dwash = 2 * aero["cla_w"] / (math.pi * WG["A"])  # Nelson: d eps / d alpha = 2 CLa_w / (pi A)
    x_ac_h = HT["x_apex"] + HG["y_mac"] * HG["tan_le"] + 0.25 * HG["mac"]
    l_t = x_ac_h - (-cg[0])
    zh_mac = VG["y_mac"]
    x_ac_v = VT["x_apex"] + zh_mac * VG["tan_le"] + 0.25 * VG["mac"]
    l_v = x_ac_v - (-cg[0])
    z_v = cg[2] - (VT["z_root"] - zh_mac)  # fin MAC quarter chord above the CG
    # sidewash and fin efficiency (Nelson ch. 2, from DATCOM):
    # eta_v (1 + d sigma / d beta) = 0.724 + 3.06 (Sv/S)/(1 + cos Lambda_c/4) + 0.4 z_w/d + 0.009 A
    sidewash = (0.724 + 3.06 * (VT["S"] / S) / (1 + math.cos(WING["sweep_c4"]))
                + 0.4 * WING["z_root"] / FUS_D + 0.009 * WG["A"])
    cols = RIGID_COLS + SURFACE_NAMES + ["incidence"]
    anti = ("beta", "p_nd", "r_nd", "aileron", "rudder")
    A, _ = strip_matrices(strips, RIGID_ROWS, cols, [], b_ref, surf, dwash, sidewash, v_hat,
                          anti_cols=anti)
    At, _ = strip_matrices(strips, RIGID_ROWS, ["alpha"], [], b_ref, surf, dwash, sidewash, v_hat,
                           kinds=["htail"])
    col = {k: A[:, i] for i, k in enumerate(cols)}
    CL = lambda v: np.dot(v[0:3], lift_dir) / S
    CY = lambda v: v[1] / S
    Cl = lambda v: v[3] / (S * b)
    Cm = lambda v: v[4] / (S * c)
    Cn = lambda v: v[5] / (S * b)
    rate = 2 * b_ref / b  # C per p_nd -> C per p_hat
    d = {}
    d["dwash"] = dwash
    d["sidewash"] = sidewash
    d["l_t"], d["l_v"], d["z_v"] = l_t, l_v, z_v
    d["V_H"] = HT["S"] * l_t / (S * c)
    d["V_V"] = VT["S"] * l_v / (S * b)
    # longitudinal: wing-body from handbook formulas, tail from the tail strips
    h_cg = CG_MAC_FRACTION
    cla_wb = aero["cla_wb"]
    cl_inc, cm_inc = CL(col["incidence"]), Cm(col["incidence"])  # = eta S_h/S CLa_h, -eta V_H CLa_h
    d["CLa_wb"] = cla_wb
    d["CLa_t"] = CL(At[:, 0])
    d["CLa"] = cla_wb + d["CLa_t"]
    cma_fus = K_F_PERKINS_HAGE * FUS_D**2 * FUS_L / (S * c) / DEG  # Perkins & Hage, per rad
    d["Cma_fus"] = cma_fus
    d["Cma_wb"] = cla_wb * (h_cg - H_AC_WB)
    d["Cma_t"] = Cm(At[:, 0])
    d["Cma"] = d["Cma_wb"] + cma_fus + d["Cma_t"]
    # pitch rate (Nelson ch. 3): tail 2 eta V_H CLa_h, Cm_q tail x 1.1 for wing and fuselage;
    # wing CL_q from DATCOM (1/2 + 2 xbar/c) CLa_w, xbar = CG to wing-body ac (positive aft)
    evh = -cm_inc
    xbar = (H_AC_WB - h_cg)
    d["CLq_t"] = 2 * evh
    d["CLq_w"] = (0.5 + 2 * xbar) * aero["cla_w"]
    d["Cmq_t"] = -1.1 * 2 * evh * l_t / c
    d["CLad"] = 2 * evh * dwash
    d["Cmad"] = -2 * evh * dwash * l_t / c
    d["CLq"] = d["CLq_t"] + d["CLq_w"] + d["CLad"]  # alpha-dot folded into q (no alpha_dot variable)
    d["Cmq"] = d["Cmq_t"] + d["Cmad"]
    d["CLde"] = CL(col["elevator"])
    d["Cmde"] = Cm(col["elevator"])
    a0l = WING["alpha0"]
    alpha_h0 = i_h + dwash * a0l
    d["alpha_h0"] = alpha_h0
    d["CL0"] = cla_wb * (-a0l) + cl_inc * alpha_h0
    d["Cm0"] = WING["cm_ac"] + cla_wb * (-a0l) * (h_cg - H_AC_WB) + cm_inc * alpha_h0
    d["i_h"] = i_h
    # drag
    sw = wetted_area()
    d["S_wet"] = sum(sw.values())
    d["CD0"] = CFE_CIVIL_TRANSPORT * d["S_wet"] / S
    d["e"] = oswald_e(WG["A"])
    d["K"] = 1 / (math.pi * WG["A"] * d["e"])
    # lateral-directional
    wing_r = [sp for sp in strips if sp.kind == "wing_right"]
    sum_y = sum(sp.lift_trim * sp.r_q[1] * sp.width for sp in wing_r)
    sum_y2 = sum(sp.lift_trim * sp.r_q[1] ** 2 * sp.width for sp in wing_r)
    cd_c = lambda sp: CFE_CIVIL_TRANSPORT * 2.04 * sp.chord + d["K"] * sp.lift_trim**2 / sp.chord
    sum_d2 = sum(cd_c(sp) * sp.r_q[1] ** 2 * sp.width for sp in wing_r)
    d["Clb_sweep"] = -4 * math.tan(WING["sweep_c4"]) * sum_y / (S * b)
    d["Clb_zw"] = 1.2 * math.sqrt(WG["A"]) * (WING["z_root"] / b) * (2 * FUS_D / b)  # per rad
    d["Clr_wing"] = 8 * sum_y2 / (S * b * b)
    d["Cnp_wing"] = -4 * sum_y2 / (S * b * b)
    d["Cnr_wing"] = -8 * sum_d2 / (S * b * b)
    s0 = 0.7 * math.pi * FUS_R**2
    d["CYb_fus"] = -2 * 1.5 * s0 / S
    s_bs = 0.83 * FUS_L * FUS_D
    d["Cnb_fus"] = -0.0011 * 1.7 * (s_bs / S) * (FUS_L / b) / DEG
    d["CYb"] = CY(col["beta"]) + d["CYb_fus"]
    d["Clb"] = Cl(col["beta"]) + d["Clb_sweep"] + d["Clb_zw"]
    d["Cnb"] = Cn(col["beta"]) + d["Cnb_fus"]
    d["Clp"] = Cl(col["p_nd"]) * rate
    d["Cnp"] = Cn(col["p_nd"]) * rate + d["Cnp_wing"]
    d["Clr"] = Cl(col["r_nd"]) * rate + d["Clr_wing"]
    d["Cnr"] = Cn(col["r_nd"]) * rate + d["Cnr_wing"]
    d["Clda"] = Cl(col["aileron"])
    d["Cnda"] = Cn(col["aileron"]) - 2 * d["K"] * flight["CL"] * d["Clda"]  # adverse yaw
    d["CYdr"] = CY(col["rudder"])
    d["Cldr"] = Cl(col["rudder"])
    d["Cndr"] = Cn(col["rudder"])
    for k in ("alpha", "beta", "p_nd", "q_nd", "r_nd", "elevator", "aileron", "rudder"):
        d["strip_" + k] = col[k]
    return d


def linear_trim(d, flight, thrust_z):
    """Level-flight linear trim: CL qS + T sin(alpha) = W, Cm qSc + T z_T = 0, T = D."""
    q, S, c = flight["qbar"], WING["S"], WG["mac"]
    W = MASS_TOTAL * G0
    alpha, de = 0.03, 0.0
    for _ in range(50):
        cl = d["CL0"] + d["CLa"] * alpha + d["CLde"] * de
        cd = d["CD0"] + d["K"] * cl * cl + flight["dcd_wave"]
        T = cd * q * S
        a_new = (W - T * math.sin(alpha) - q * S * (d["CL0"] + d["CLde"] * de)) / (q * S * d["CLa"])
        de_new = -(d["Cm0"] + d["Cma"] * a_new + T * thrust_z / (q * S * c)) / d["Cmde"]
        if abs(a_new - alpha) < 1e-13 and abs(de_new - de) < 1e-13:
            break
        alpha, de = a_new, de_new
    return alpha, de, T


def cl_table(d):
    """CL(alpha): linear to 8 deg, quadratic rounding to CL_max at the stall angle, a gentle
    post-stall drop, clamped outside -12..22 deg (and mirrored rounding below -6 deg)."""
    a_b = 8.0 * DEG
    cl_lin = lambda a: d["CL0"] + d["CLa"] * a
    cl_b = cl_lin(a_b)
    cl_max = 1.35
    a_s = a_b + 2 * (cl_max - cl_b) / d["CLa"]
    a_nb = -6.0 * DEG
    cl_nb = cl_lin(a_nb)
    cl_min = -0.75
    a_ns = a_nb - 2 * (cl_nb - cl_min) / d["CLa"]

    def cl(a):
        if a <= a_ns:
            return cl_min * (1 - 0.15 * min(1.0, (a_ns - a) / (6 * DEG)))
        if a < a_nb:
            return cl_min + (cl_nb - cl_min) * ((a - a_ns) / (a_nb - a_ns)) ** 2
        if a <= a_b:
            return cl_lin(a)
        if a <= a_s:
            return cl_max - (cl_max - cl_b) * ((a_s - a) / (a_s - a_b)) ** 2
        return cl_max - 0.2 * min(1.0, (a - a_s) / (6 * DEG))

    bps_deg = [-12, -10, -8, -6] + list(range(-4, 15)) + [15, 16, 18, 20, 22]
    bps = [v * DEG for v in bps_deg]
    return bps, [cl(a) for a in bps], dict(a_s=a_s, cl_max=cl_max, a_ns=a_ns, cl_min=cl_min, cl=cl)


def cd_table(d, bps, cls, a_break=8.0 * DEG):
    vals = []
    for a, cl in zip(bps, cls):
        sep = 2.0 * (a - a_break) ** 2 if a > a_break else (2.0 * (a + 10 * DEG) ** 2 if a < -10 * DEG else 0.0)
        vals.append(d["CD0"] + d["K"] * cl * cl + sep)
    return vals


# =============================================================================================
# 7. A Python mirror of flexair-core's equations of motion (docs/physics.md, *Equations of
#    motion*), evaluated on the spec dict exactly as written, for trim, linearization and the
#    checks.
# =============================================================================================

AERO_VARS = ["alpha", "beta", "mach", "altitude", "airspeed", "qbar", "p_hat", "q_hat", "r_hat"]


def table_eval(t, vars_):
    bps = t["breakpoints"]
    vals = t["values"]
    dims = len(bps)
    clamp = t.get("extrapolation", "clamp") == "clamp"
    idx, w, single = [], [], []
    for dd in range(dims):
        bp = bps[dd]
        v = vars_[t["variables"][dd]]
        if len(bp) == 1:
            idx.append(0); w.append(0.0); single.append(True)
            continue
        i = int(np.searchsorted(bp, v, side="right")) - 1
        i = min(max(i, 0), len(bp) - 2)
        tt = (v - bp[i]) / (bp[i + 1] - bp[i])
        if clamp:
            tt = min(max(tt, 0.0), 1.0)
        idx.append(i); w.append(tt); single.append(False)
    strides = [1] * dims
    for dd in range(dims - 2, -1, -1):
        strides[dd] = strides[dd + 1] * len(bps[dd + 1])
    base = sum(i * s for i, s in zip(idx, strides))
    acc = 0.0
    for corner in range(1 << dims):
        weight, off, skip = 1.0, base, False
        for dd in range(dims):
            if (corner >> dd) & 1:
                if single[dd]:
                    skip = True
                    break
                weight *= w[dd]
                off += strides[dd]
            elif not single[dd]:
                weight *= 1.0 - w[dd]
        if not skip:
            acc += weight * vals[off]
    return acc


def coef_eval(terms, vars_):
    tot = 0.0
    for t in terms:
        v = t["constant"] if "constant" in t else table_eval(t["table"], vars_)
        for f in t.get("factors", []):
            v *= vars_[f]
        tot += v
    return tot


def euler_dcm(phi, theta, psi):
    """C_nb for 3-2-1 Euler angles."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, s_t = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([
        [ct * cp, sf * s_t * cp - cf * sp, cf * s_t * cp + sf * sp],
        [ct * sp, sf * s_t * sp + cf * cp, cf * s_t * sp - sf * cp],
        [-s_t, sf * ct, cf * ct]])


class FlexModel:
    """x = [x_n, y_n, z_n, phi, theta, psi, u, v, w, p, q, r, eta.., eta_dot.., thrust..];
    surfaces are taken at their commanded deflection (actuators in equilibrium)."""

    def __init__(self, spec):
        self.spec = spec
        ref = spec["reference"]
        require(ref["frame"] == "body", "the Python model reads body-frame files only")
        self.S, self.c, self.b = ref["area_m2"], ref["chord_m"], ref["span_m"]
        cgm = np.array(spec["mass"]["cg_m"])
        self.arp = np.array(ref["aero_reference_point_m"]) - cgm
        self.m = spec["mass"]["mass_kg"]
        i = spec["mass"]["inertia"]
        self.I = np.array([[i["ixx_kg_m2"], -i.get("ixy_kg_m2", 0.0), -i.get("ixz_kg_m2", 0.0)],
                           [-i.get("ixy_kg_m2", 0.0), i["iyy_kg_m2"], -i.get("iyz_kg_m2", 0.0)],
                           [-i.get("ixz_kg_m2", 0.0), -i.get("iyz_kg_m2", 0.0), i["izz_kg_m2"]]])
        self.Iinv = np.linalg.inv(self.I)
        self.points = {n: np.array(p["position_m"]) - cgm for n, p in spec["points"].items()}
        self.modes = spec.get("modes", [])
        self.nm = len(self.modes)
        self.phi = {n: np.array([md["shapes"][n]["translation"] for md in self.modes]).reshape(-1, 3)
                    for n in self.points}
        self.psi = {n: np.array([md["shapes"][n]["rotation"] for md in self.modes]).reshape(-1, 3)
                    for n in self.points}
        self.mgen = np.array([md["generalized_mass_kg"] for md in self.modes])
        self.omega = np.array([2 * math.pi * md["frequency_hz"] for md in self.modes])
        self.zeta = np.array([md["damping_ratio"] for md in self.modes])
        self.surfaces = [s["name"] for s in spec.get("surfaces", [])]
        self.engines = spec.get("engines", [])
        self.ne = len(self.engines)
        self.gaf = spec.get("gaf")
        if self.gaf:
            self.gA0 = np.array(self.gaf["quasi_steady"]["a0"])
            self.gA1 = np.array(self.gaf["quasi_steady"].get("a1", np.zeros_like(self.gA0)))
        self.aero = spec["aero"]
        self.n = 12 + 2 * self.nm + self.ne
        self.mode_names = [md["name"] for md in self.modes]

    def names(self):
        return (["x_n", "y_n", "z_n", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]
                + [f"eta.{n}" for n in self.mode_names] + [f"eta_dot.{n}" for n in self.mode_names]
                + [f"thrust.{e['name']}" for e in self.engines])

    def deriv(self, x, u, out=None):
        nm, ne = self.nm, self.ne
        phi_e, th_e, psi_e = x[3:6]
        cnb = euler_dcm(phi_e, th_e, psi_e)
        vel = x[6:9]
        om = x[9:12]
        eta = x[12:12 + nm]
        etad = x[12 + nm:12 + 2 * nm]
        thr = x[12 + 2 * nm:12 + 2 * nm + ne]
        h = -x[2]
        rho, a_snd, _, _ = atmosphere(h)
        g_b = cnb.T @ np.array([0.0, 0.0, G0])
        vt = np.linalg.norm(vel)
        alpha = math.atan2(vel[2], vel[0])
        beta = math.asin(max(-1.0, min(1.0, vel[1] / vt)))
        qbar = 0.5 * rho * vt * vt
        vars_ = dict(alpha=alpha, beta=beta, mach=vt / a_snd, altitude=h, airspeed=vt, qbar=qbar,
                     p_hat=om[0] * self.b / (2 * vt), q_hat=om[1] * self.c / (2 * vt),
                     r_hat=om[2] * self.b / (2 * vt))
        for s in self.surfaces:
            vars_[s] = u.get(s, 0.0)
        ae = self.aero
        cl, cd, cy = (coef_eval(ae.get(k, []), vars_) for k in ("CL", "CD", "CY"))
        cr, cm, cn = (coef_eval(ae.get(k, []), vars_) for k in ("Cl", "Cm", "Cn"))
        sa, ca = math.sin(alpha), math.cos(alpha)
        sb, cb = math.sin(beta), math.cos(beta)
        cbw = np.array([[ca * cb, -ca * sb, -sa], [sb, cb, 0.0], [sa * cb, -sa * sb, ca]])
        qs = qbar * self.S
        f = cbw @ np.array([-cd, cy, -cl]) * qs
        mom = np.array([qs * self.b * cr, qs * self.c * cm, qs * self.b * cn]) + np.cross(self.arp, f)
        qgen = np.zeros(nm)
        dx = np.zeros(self.n)
        # GAF
        if self.gaf:
            bref = self.gaf["reference_semichord_m"]
            xi, xid = [], []
            for cname in self.gaf["inputs"]:
                if cname == "alpha":
                    xi.append(alpha); xid.append(0.0)
                elif cname == "beta":
                    xi.append(beta); xid.append(0.0)
                elif cname in ("p_nd", "q_nd", "r_nd"):
                    xi.append(om["pqr".index(cname[0])] * bref / vt); xid.append(0.0)
                elif cname in self.surfaces:
                    xi.append(u.get(cname, 0.0)); xid.append(0.0)
                elif cname.startswith("gust_"):  # no gusts in the generator's checks
                    xi.append(0.0); xid.append(0.0)
                else:
                    k = self.mode_names.index(cname)
                    xi.append(eta[k]); xid.append(etad[k])
            outv = qbar * (self.gA0 @ np.array(xi) + bref / vt * (self.gA1 @ np.array(xid)))
            for r, rname in enumerate(self.gaf["outputs"]):
                if rname in RIGID_ROWS[:3]:
                    f[RIGID_ROWS.index(rname)] += outv[r]
                elif rname in RIGID_ROWS[3:]:
                    mom[RIGID_ROWS.index(rname) - 3] += outv[r]
                else:
                    qgen[self.mode_names.index(rname)] += outv[r]
        # engines
        f_t = np.zeros(3)
        m_t = np.zeros(3)
        for ie, e in enumerate(self.engines):
            p = e["point"]
            d = self.phi[p].T @ eta if nm else np.zeros(3)
            th = self.psi[p].T @ eta if nm else np.zeros(3)
            cbl = np.eye(3) + skew(th)
            axis = np.array(e.get("thrust_axis", [1.0, 0.0, 0.0]))
            fe = cbl @ (axis / np.linalg.norm(axis)) * thr[ie]
            r = self.points[p] + d
            f_t += fe
            m_t += np.cross(r, fe)
            if nm:
                qgen += self.phi[p] @ fe
            ratio = table_eval(e["thrust_table"], vars_) if "thrust_table" in e else 1.0
            tc = min(max(u.get(e.get("throttle", "throttle"), 0.0), 0.0), 1.0) * e["max_thrust_n"] * ratio
            dx[12 + 2 * nm + ie] = (tc - thr[ie]) / e["spool_time_constant_s"]
        if nm:
            etadd = qgen / self.mgen - 2 * self.zeta * self.omega * etad - self.omega**2 * eta
            dx[12:12 + nm] = etad
            dx[12 + nm:12 + 2 * nm] = etadd
        ftot = f + f_t
        mtot = mom + m_t
        dx[0:3] = cnb @ vel
        tt = math.tan(th_e)
        sf, cf = math.sin(phi_e), math.cos(phi_e)
        dx[3] = om[0] + tt * (sf * om[1] + cf * om[2])
        dx[4] = cf * om[1] - sf * om[2]
        dx[5] = (sf * om[1] + cf * om[2]) / math.cos(th_e)
        dx[6:9] = ftot / self.m + g_b - np.cross(om, vel)
        dx[9:12] = self.Iinv @ (mtot - np.cross(om, self.I @ om))
        if out is not None:
            out.update(alpha=alpha, qbar=qbar, mach=vt / a_snd, f_aero=f, m_aero=mom, thrust=thr.copy(),
                       qgen=qgen, CL=cl, CD=cd, Cm=cm)
        return dx

    def state(self, alpha, theta, eta=None, thrust=None, h=ALT, v=TAS):
        x = np.zeros(self.n)
        x[2] = -h
        x[4] = theta
        x[6] = v * math.cos(alpha)
        x[8] = v * math.sin(alpha)
        if eta is not None and self.nm:
            x[12:12 + self.nm] = eta
        if thrust is not None:
            x[12 + 2 * self.nm:] = thrust
        return x

    def commanded_thrust(self, x, u):
        h = -x[2]
        vt = np.linalg.norm(x[6:9])
        vars_ = dict(altitude=h, mach=vt / atmosphere(h)[1])
        out = []
        for e in self.engines:
            ratio = table_eval(e["thrust_table"], vars_) if "thrust_table" in e else 1.0
            out.append(min(max(u.get("throttle", 0.0), 0.0), 1.0) * e["max_thrust_n"] * ratio)
        return np.array(out)

    def trim_level(self, h=ALT, v=TAS, guess=(0.03, 0.0, 0.6)):
        """Wings-level, straight and level flight: unknowns alpha (= theta), elevator, throttle
        and the static eta; residuals u', w', q' and eta''."""
        nm = self.nm

        def build(z):
            a, de, thr = z[0], z[1], z[2]
            u = {"elevator": de, "throttle": thr}
            x = self.state(a, a, z[3:3 + nm], None, h, v)
            x[12 + 2 * nm:] = self.commanded_thrust(x, u)
            return x, u

        def res(z):
            x, u = build(z)
            dx = self.deriv(x, u)
            return np.concatenate([dx[[6, 8, 10]], dx[12 + nm:12 + 2 * nm]])

        z = np.concatenate([np.array(guess, float), np.zeros(nm)])
        for it in range(40):
            r = res(z)
            if np.max(np.abs(r)) < 1e-10:
                break
            J = np.zeros((len(z), len(z)))
            for j in range(len(z)):
                dz = np.zeros(len(z))
                dz[j] = 1e-7
                J[:, j] = (res(z + dz) - res(z - dz)) / 2e-7
            z = z - np.linalg.solve(J, r)
        require(np.max(np.abs(res(z))) < 1e-8, f"trim did not converge: {res(z)}")
        x, u = build(z)
        return x, u, z

    def jacobian(self, x, u):
        n = self.n
        A = np.zeros((n, n))
        for j in range(n):
            hstep = 1e-6 * max(1.0, abs(x[j]))
            xp, xm = x.copy(), x.copy()
            xp[j] += hstep
            xm[j] -= hstep
            A[:, j] = (self.deriv(xp, u) - self.deriv(xm, u)) / (2 * hstep)
        return A


# =============================================================================================
# 8. Build the model and the spec dict
# =============================================================================================


def sig(x, digits=10):
    if x == 0.0:
        return 0.0
    return float(f"{x:.{digits}g}")


def rounded(obj):
    if isinstance(obj, float):
        require(math.isfinite(obj), "non-finite number in the spec")
        return sig(obj)
    if isinstance(obj, (int, np.integer)) and not isinstance(obj, bool):
        return float(obj)
    if isinstance(obj, np.floating):
        return sig(float(obj))
    if isinstance(obj, dict):
        return {k: rounded(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [rounded(v) for v in obj]
    return obj


def build_model():
    global ALPHA_REF
    info = {}
    x_le0 = place_wing()
    st = build_structure(x_le0)
    _, M, _, _, _ = assemble(st)
    mass, cg, J = mass_properties(st, M)
    require(abs(mass - MASS_TOTAL) < 1e-6 * MASS_TOTAL, f"mass bookkeeping: {mass}")
    modes_all, K, M = solve_modes(st)
    kept = select_modes(st, modes_all, M, cg)
    pts = point_definitions(st, cg)
    rho, a_snd, _, _ = atmosphere(ALT)
    mach = TAS / a_snd
    qbar = 0.5 * rho * TAS * TAS
    W = MASS_TOTAL * G0
    flight = dict(rho=rho, mach=mach, qbar=qbar, CL=W / (qbar * WING["S"]))
    thrust_z = float(np.mean([pts[n]["pos"][2] for n in ENGINE_Y])) - cg[2]
    alpha = 0.05
    for _ in range(6):
        ALPHA_REF = alpha
        flight["alpha"] = alpha
        strips, aero = build_strips(st, cg, mach, alpha, flight["CL"])
        # horizontal-tail incidence for the target trim elevator (secant)
        cl_guess = flight["CL"]
        flight["dcd_wave"] = wave_drag(mach, cl_guess)[0]

        def de_err(i_h):
            dd = derive_coefficients(st, cg, strips, aero, flight, i_h)
            return linear_trim(dd, flight, thrust_z)[1] - ELEVATOR_TRIM_TARGET

        h0, h1 = -1.0 * DEG, 1.0 * DEG
        e0, e1 = de_err(h0), de_err(h1)
        for _ in range(20):
            h2 = h1 - e1 * (h1 - h0) / (e1 - e0)
            h0, e0, h1 = h1, e1, h2
            e1 = de_err(h1)
            if abs(e1) < 1e-14:
                break
        d = derive_coefficients(st, cg, strips, aero, flight, h1)
        a_new, de, T = linear_trim(d, flight, thrust_z)
        flight["CL"] = d["CL0"] + d["CLa"] * a_new + d["CLde"] * de
        if abs(a_new - alpha) < 1e-12:
            alpha = a_new
            break
        alpha = a_new
    ALPHA_REF = alpha
    info.update(m_fus_group=st.m_fus_group, x_le0=x_le0, mass=mass, cg=cg, J=J, flight=flight, d=d, aero=aero, st=st,
                modes_all=modes_all, kept=kept, pts=pts, thrust_z=thrust_z, lin_trim=(alpha, de, T))
    strip_shapes(st, strips, kept)
    info["strips"] = strips
    info["loads"] = loads_model(info)
    return info


def build_gaf(info):
    kept, strips, d = info["kept"], info["strips"], info["d"]
    b_ref = WG["mac"] / 2
    alpha = info["flight"]["alpha"]
    v_hat = np.array([math.cos(alpha), 0.0, math.sin(alpha)])
    names = [m["name"] for m in kept]
    rows = RIGID_ROWS + names
    gust = [f"gust_{a}.{z}" for z in ZONES for a in ("w", "v")]
    cols = RIGID_COLS + SURFACE_NAMES + names + gust
    anti = (["beta", "p_nd", "r_nd", "aileron", "rudder"] + [m["name"] for m in kept if m["sym"] == "anti"]
            + [c for c in gust if c.startswith("gust_v")])
    A0, A1 = strip_matrices(strips, rows, cols, kept, b_ref, surface_defs(), d["dwash"],
                            d["sidewash"], v_hat, anti_cols=anti)
    sym_of = {m["name"]: m["sym"] == "sym" for m in kept}
    parity_r = [(r in SYM_ROWS) if r in RIGID_ROWS else sym_of[r] for r in rows]
    parity_c = [(c in SYM_COLS) if c in RIGID_COLS + SURFACE_NAMES else sym_of.get(c) for c in cols]
    scale0 = np.max(np.abs(A0))
    scale1 = np.max(np.abs(A1))
    for i, r in enumerate(rows):
        for j, c in enumerate(cols):
            if r in RIGID_ROWS and (c in RIGID_COLS + SURFACE_NAMES or c in gust):
                # the RR part lives in the coefficient build-up; the gust columns' rigid rows
                # are the zones' cl_alpha and cy_beta
                A0[i, j] = A1[i, j] = 0.0
            elif c in gust:
                continue
            elif parity_r[i] != parity_c[j]:
                require(abs(A0[i, j]) < 1e-9 * scale0 and abs(A1[i, j]) < 1e-9 * scale1,
                        f"GAF symmetry violated at ({r}, {c})")
                A0[i, j] = A1[i, j] = 0.0
    # a one-sided zone loads symmetric and antisymmetric modes; its mirror zone loads them with
    # the parity of the row (a lateral gust also changes sign in the mirror): enforce exactly
    for z_r in ("wing_in_r", "wing_out_r", "htp_r"):
        z_l = z_r[:-1] + "l"
        for a in ("w", "v"):
            jr, jl = cols.index(f"gust_{a}.{z_r}"), cols.index(f"gust_{a}.{z_l}")
            sign = np.array([1.0 if p else -1.0 for p in parity_r]) * (1.0 if a == "w" else -1.0)
            require(np.max(np.abs(A0[:, jl] - sign * A0[:, jr])) < 1e-9 * scale0,
                    f"gust columns of {z_r} and {z_l} are not mirror images")
            A0[:, jl] = sign * A0[:, jr]
    return dict(rows=rows, cols=cols, A0=A0, A1=A1, b_ref=b_ref)


# ---------------------------------------------------------------------------------------------
# Loads model: aerodynamic zones, lumped masses, monitoring stations
# ---------------------------------------------------------------------------------------------


def axes_along(e):
    """Station axes [roll, pitch, yaw] (deg, 3-2-1, relative to the body axes) whose y axis is
    the unit vector e and whose x axis is horizontal: C_bs = R_z(yaw) R_x(roll) has the column
    y_s = (-sin(yaw) cos(roll), cos(yaw) cos(roll), sin(roll))."""
    e = np.asarray(e, float) / np.linalg.norm(e)
    roll, yaw = math.asin(e[2]), math.atan2(-e[0], e[1])
    cz, sz, cx, sx = math.cos(yaw), math.sin(yaw), math.cos(roll), math.sin(roll)
    c_bs = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]]) @ \
        np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    require(np.max(np.abs(c_bs[:, 1] - e)) < 1e-12, "station axes")
    return [roll / DEG, 0.0, yaw / DEG], c_bs


def loads_model(info):
    """Aerodynamic zones (for gust penetration and the station sums), the lumped masses and the
    monitoring stations of the example (docs/loads.md)."""
    st, strips, d, cg, pts = info["st"], info["strips"], info["d"], info["cg"], info["pts"]
    a0 = info["flight"]["alpha"]
    v_hat = np.array([math.cos(a0), 0.0, math.sin(a0)])
    lift_dir = np.array([math.sin(a0), 0.0, -math.cos(a0)])
    S, c = WING["S"], WG["mac"]
    b_ref = c / 2
    surf = surface_defs()
    cl0_wb = d["CLa_wb"] * (-WING["alpha0"])
    cl0_t = d["CL0"] - cl0_wb
    raw = {}
    for z in ZONES:
        A, _ = strip_matrices(strips, RIGID_ROWS, ["alpha", "beta"], [], b_ref, surf, d["dwash"],
                              d["sidewash"], v_hat, anti_cols=("beta",), zone=z)
        group = [sp for sp in strips if sp.zone == z]
        w = np.array([sp.a * sp.csch * sp.width * sp.weight for sp in group])
        pos = sum(wi * sp.r_q for wi, sp in zip(w, group)) / np.sum(w)
        raw[z] = dict(cl=np.dot(A[0:3, 0], lift_dir) / S, cy=A[1, 1] / S, pos=pos)
    wing_strip_cla = sum(raw[z]["cl"] for z in ZONES if z.startswith("wing"))
    zones = []
    for z in ZONES:
        r = raw[z]
        if z.startswith("wing"):
            # the wing strips carry the wing-body lift slope of the build-up (the handbook value,
            # with the fuselage carry-over); their dihedral and alpha projections make the strip
            # sum differ slightly, so their shares scale to it
            share = r["cl"] / wing_strip_cla
            cla, cl0 = d["CLa_wb"] * share, cl0_wb * share
        elif z.startswith("htp"):
            cla, cl0 = r["cl"], cl0_t * r["cl"] / d["CLa_t"]
        else:
            cla, cl0 = 0.0, 0.0
        zones.append(dict(name=z, position_m=clean_vec(r["pos"], 1e-12), cl_alpha=cla,
                          cy_beta=r["cy"], cl0=cl0))
    require(abs(sum(zz["cl_alpha"] for zz in zones) - d["CLa"]) < 1e-9 * d["CLa"], "zone lift slopes")
    require(abs(sum(zz["cl0"] for zz in zones) - d["CL0"]) < 1e-9 * abs(d["CL0"]), "zone CL0 shares")
    cm_of = lambda zs: sum(zz["cl_alpha"] * (zz["position_m"][2] * lift_dir[0] - zz["position_m"][0] * lift_dir[2])
                           for zz in zs) / c
    # The strips put the exposed wing's lift further aft than the build-up's handbook wing-body
    # aerodynamic centre (H_AC_WB). The wing zones move forward together by dx so that their
    # lift acts where the build-up's does: the zones' Cm_alpha is then the build-up's without
    # the fuselage's (Munk) moment, which has no lift to carry, and a uniform gust pitches the
    # aircraft as a change of alpha does up to that moment.
    cma_strips = cm_of(zones)
    target = d["Cma"] - d["Cma_fus"]
    wing = [zz for zz in zones if zz["name"].startswith("wing")]
    dx = (target - cma_strips) * c / (-lift_dir[2] * sum(zz["cl_alpha"] for zz in wing))
    for zz in wing:
        zz["position_m"] = [zz["position_m"][0] + dx] + list(zz["position_m"][1:])
    cma_z = cm_of(zones)
    require(abs(cma_z - target) < 1e-9 * abs(target), "zone pitching moment")
    cyb_z = sum(zz["cy_beta"] for zz in zones)
    masses = [dict(point=n, mass_kg=p["mass"]) for n, p in pts.items() if "mass" in p]
    # stations
    wr = st.member_nodes["wing_right"]
    y_mid = mid_wing_y(st)
    n_root = min(wr, key=lambda n: abs(st.pos[n][1] - FUS_R))
    n_mid = min(wr, key=lambda n: abs(st.pos[n][1] - y_mid))
    e_wing = st.pos[wr[-1]] - st.pos[n_root]
    hr = st.member_nodes["htail_right"]
    e_htp = st.pos[hr[-1]] - st.pos[hr[0]]
    wing_axes, _ = axes_along(e_wing)
    htp_axes, _ = axes_along(e_htp)
    wing_groups = lambda ks: [f"mass_wing_r_{k}" for k in ks]
    aft = ["mass_fus_aft", "mass_fus_tail", "mass_htp_centre", "mass_htp_r_1", "mass_htp_r_2",
           "mass_htp_l_1", "mass_htp_l_2", "mass_fin_1", "mass_fin_2"]
    stations = [
        dict(name="wing_root_r", position_m=clean_vec(st.pos[n_root] - cg, 1e-12), axes_deg=wing_axes,
             points=wing_groups([1, 2, 3, 4]), zones=["wing_in_r", "wing_out_r"]),
        dict(name="wing_mid_r", position_m=clean_vec(st.pos[n_mid] - cg, 1e-12), axes_deg=wing_axes,
             points=wing_groups([3, 4]), zones=["wing_out_r"]),
        dict(name="htp_root_r", position_m=clean_vec(st.pos[hr[0]] - cg, 1e-12), axes_deg=htp_axes,
             points=["mass_htp_r_1", "mass_htp_r_2"], zones=["htp_r"]),
        dict(name="fuselage_wing", position_m=clean_vec(np.array([-fuselage_cut_xs(st), 0.0, 0.0]) - cg, 1e-12),
             points=aft, zones=["htp_r", "htp_l", "fin"]),
    ]
    for sta in stations:
        for n in sta["points"]:
            require(n in pts and "mass" in pts[n], f"station {sta['name']}: {n} is not a lumped mass")
    return dict(zones=zones, masses=masses, stations=stations, cma_zones=cma_z, cyb_zones=cyb_z,
                cma_strips=cma_strips, dx_wing=dx,
                y_mid=y_mid, xs_cut=fuselage_cut_xs(st))


def build_spec(info, gaf, trim_flex=None, trim_rigid=None, flexible=True):
    d, flight, cg, kept, pts = info["d"], info["flight"], info["cg"], info["kept"], info["pts"]
    st = info["st"]
    J = info["J"]
    bps, cls, _ = cl_table(d)
    cds = cd_table(d, bps, cls)
    mach_bps = [0.0, 0.70, 0.74, 0.76, 0.78, 0.80, 0.82, 0.84, 0.86, 0.88, 0.90, 0.95]
    wave = [wave_drag(m, flight["CL"])[0] for m in mach_bps]
    alt_bps = [float(h) for h in range(0, 14001, 1000)]
    thr_mach = [0.0, 0.2, 0.4, 0.6, 0.7, 0.8, 0.9, 1.0]
    thr_vals = [thrust_ratio(h, m) for h in alt_bps for m in thr_mach]
    points = {}
    for n, p in pts.items():
        points[n] = {"position_m": clean_vec(p["pos"] - cg, 1e-12)}
    modes = []
    if flexible:
        for md in kept:
            shapes = {}
            for n, p in pts.items():
                tr, rot = point_shape(st, p, md["full"], md["sym"], pts)
                shapes[n] = {"translation": clean_vec(tr, 1e-8), "rotation": clean_vec(rot, 1e-9)}
            modes.append({"name": md["name"], "frequency_hz": md["freq"],
                          "damping_ratio": STRUCT_DAMPING, "generalized_mass_kg": md["gm"],
                          "symmetry": "symmetric" if md["sym"] == "sym" else "antisymmetric",
                          "shapes": shapes})
    act = lambda tau: {"model": "first_order", "time_constant_s": tau}
    surfaces = [
        {"name": "elevator", "point": "tail", "min_deg": -30.0, "max_deg": 20.0,
         "rate_limit_deg_s": 40.0, "actuator": act(0.06)},
        {"name": "aileron", "min_deg": -25.0, "max_deg": 25.0, "rate_limit_deg_s": 45.0,
         "actuator": act(0.07)},
        {"name": "rudder", "point": "tail", "min_deg": -30.0, "max_deg": 30.0,
         "rate_limit_deg_s": 40.0, "actuator": act(0.08)},
    ]
    thrust_table = {"variables": ["altitude", "mach"], "breakpoints": [alt_bps, thr_mach],
                    "values": thr_vals, "extrapolation": "clamp"}
    engines = [{"name": n, "point": n, "max_thrust_n": 2 * ENGINE_THRUST_SL, "throttle": "throttle",
                "thrust_axis": [1.0, 0.0, 0.0], "spool_time_constant_s": ENGINE_SPOOL_TAU,
                "thrust_table": thrust_table} for n in ENGINE_Y]
    sensors = [
        {"name": "cg_accel", "point": "cg_point", "kind": "accelerometer"},
        {"name": "cg_gyro", "point": "cg_point", "kind": "rate_gyro"},
        {"name": "cockpit_accel", "point": "cockpit", "kind": "accelerometer"},
        {"name": "cockpit_gyro", "point": "cockpit", "kind": "rate_gyro"},
        {"name": "nose_vane", "point": "nose_boom", "kind": "vane"},
    ]
    const = lambda name, v, factors: {"name": name, "constant": v, "factors": factors}
    aero = {
        "force_axes": "wind",
        "CL": [
            {"name": "CL(alpha): CL0 + CL_alpha alpha, rounded to CL_max at the stall",
             "table": {"variables": ["alpha"], "breakpoints": [bps], "values": cls,
                       "extrapolation": "clamp"}},
            const("CL_q (incl. CL_alpha_dot)", d["CLq"], ["q_hat"]),
            const("CL_de", d["CLde"], ["elevator"]),
        ],
        "CD": [
            {"name": "CD(alpha): CD0 + K CL(alpha)^2 + separation",
             "table": {"variables": ["alpha"], "breakpoints": [bps], "values": cds,
                       "extrapolation": "clamp"}},
            {"name": "wave drag (Korn M_dd, Lock 4th-power law) at the cruise CL",
             "table": {"variables": ["mach"], "breakpoints": [mach_bps], "values": wave,
                       "extrapolation": "clamp"}},
        ],
        "CY": [const("CY_beta", d["CYb"], ["beta"]), const("CY_dr", d["CYdr"], ["rudder"])],
        "Cl": [const("Cl_beta", d["Clb"], ["beta"]), const("Cl_p", d["Clp"], ["p_hat"]),
               const("Cl_r", d["Clr"], ["r_hat"]), const("Cl_da", d["Clda"], ["aileron"]),
               const("Cl_dr", d["Cldr"], ["rudder"])],
        "Cm": [{"name": "Cm0", "constant": d["Cm0"]}, const("Cm_alpha", d["Cma"], ["alpha"]),
               const("Cm_q (incl. Cm_alpha_dot)", d["Cmq"], ["q_hat"]),
               const("Cm_de", d["Cmde"], ["elevator"])],
        "Cn": [const("Cn_beta", d["Cnb"], ["beta"]), const("Cn_p", d["Cnp"], ["p_hat"]),
               const("Cn_r", d["Cnr"], ["r_hat"]), const("Cn_da", d["Cnda"], ["aileron"]),
               const("Cn_dr", d["Cndr"], ["rudder"])],
    }
    izz = {"ixx_kg_m2": J[0, 0], "iyy_kg_m2": J[1, 1], "izz_kg_m2": J[2, 2], "ixz_kg_m2": -J[0, 2]}
    tr = trim_flex if flexible else trim_rigid
    initial = {"altitude_m": ALT, "airspeed_m_s": TAS}
    if tr is not None:
        initial["alpha_deg"] = tr["alpha"] / DEG
        initial["theta_deg"] = tr["alpha"] / DEG
        initial["controls"] = {"elevator": tr["elevator"], "throttle": tr["throttle"]}
        if flexible:
            initial["eta"] = {n: (0.0 if abs(v) < 1e-12 else v)
                              for n, v in zip([m["name"] for m in kept], tr["eta"])}
    spec = {
        "metadata": {
            "name": "transport" if flexible else "transport_rigid",
            "description": DESCRIPTION + ("" if flexible else
                                          " Rigid variant: the same aircraft without elastic modes and GAFs."),
            "provenance": PROVENANCE,
        },
        "reference": {"frame": "body", "area_m2": WING["S"], "chord_m": WG["mac"],
                      "span_m": WING["b"], "aero_reference_point_m": [0.0, 0.0, 0.0]},
        "mass": {"mass_kg": info["mass"], "cg_m": [0.0, 0.0, 0.0], "inertia": izz},
        "points": points,
    }
    if flexible:
        spec["modes"] = modes
    lm = info["loads"]
    aero["zones"] = lm["zones"]
    spec.update({"surfaces": surfaces, "engines": engines, "sensors": sensors, "aero": aero})
    if flexible:
        spec["gaf"] = {
            "reference_semichord_m": gaf["b_ref"],
            "outputs": gaf["rows"],
            "inputs": gaf["cols"],
            "quasi_steady": {"a0": [[float(v) for v in r] for r in gaf["A0"]],
                             "a1": [[float(v) for v in r] for r in gaf["A1"]]},
        }
    spec["masses"] = lm["masses"]
    spec["stations"] = lm["stations"]
    spec["initial"] = initial
    return rounded(spec)


DESCRIPTION = ("Generic flexible four-engine long-range transport (A340-300 / 747 class) in the "
               "spirit of the DLR example of Looye, AIAA-99-4192: 260 t mid-cruise, S = 380 m^2, "
               "b = 60 m, MAC 7.19 m; rigid coefficient build-up, 5 symmetric and 4 antisymmetric "
               "free-free beam modes (mean axes), quasi-steady strip-theory GAFs. Default "
               "condition 10,000 m, 240 m/s TAS (Mach 0.80). Frame: body axes, origin at the CG. "
               "Sign conventions: elevator trailing edge down > 0 (nose down), aileron right "
               "trailing edge up > 0 (right wing down), rudder trailing edge left > 0 (nose left).")
PROVENANCE = ("Generated by aircraft/generate.py (python3 aircraft/generate.py; numpy only). "
              "Geometry and masses: generic values of the A340-300 / 747 class; inertias from the "
              "free-free beam model, compared with Roskam's radius-of-gyration estimate (Airplane "
              "Design Part V) using radii derived from the 747 data of NASA CR-2144. Aerodynamics: "
              "DATCOM lift-curve slopes (via Raymer ch. 12), Nelson (Flight Stability and Automatic "
              "Control, 2nd ed.) tail, fuselage and sidewash estimates, strip theory with Schrenk "
              "loading, Raymer Cfe = 0.0030 parasite drag, Korn/Lock wave drag; cross-checked "
              "against the Boeing 747 derivatives of NASA CR-2144 (Caughey's Cornell notes, Table 5.3) "
              "and Nelson App. B. Thrust lapse sigma^0.7 (sigma^1 above 11 km) x (1 - 0.4 M). Modes: 3-D Euler-Bernoulli "
              "beam FE, structural damping 0.02. GAFs: quasi-steady strip theory (3/4-chord rule, "
              "Theodorsen non-circulatory pitch damping). Sources, methods and tables: aircraft/README.md.")


# =============================================================================================
# 9. Checks
# =============================================================================================


def eig_summary(lam):
    """(wn, zeta, period or time constant) of an eigenvalue."""
    wn = abs(lam)
    zeta = -lam.real / wn if wn > 0 else 1.0
    return wn, zeta


def classify_longitudinal(lams):
    cplx = sorted([l for l in lams if l.imag > 1e-6], key=abs)
    require(len(cplx) >= 2, f"longitudinal: expected a short period and a phugoid, got {lams}")
    return dict(phugoid=cplx[0], short_period=cplx[-1])


def classify_lateral(lams):
    cplx = [l for l in lams if l.imag > 1e-6]
    real = sorted([l.real for l in lams if abs(l.imag) <= 1e-6], key=abs)
    require(len(cplx) == 1 and len(real) >= 2, f"lateral: expected Dutch roll, roll, spiral: {lams}")
    return dict(dutch_roll=cplx[0], roll=complex(real[-1]), spiral=complex(real[0]))


def check_rigid_modes(modes, where):
    sp, ph = modes["short_period"], modes["phugoid"]
    dr, ro, spi = modes["dutch_roll"], modes["roll"], modes["spiral"]
    wn, z = eig_summary(sp)
    require(0.5 <= wn <= 1.5 and z > 0.2, f"{where}: short period wn {wn:.3f} rad/s, zeta {z:.3f}")
    wn, z = eig_summary(ph)
    require(wn < 0.2 and z > 0.0, f"{where}: phugoid wn {wn:.4f} rad/s, zeta {z:.4f}")
    wn, z = eig_summary(dr)
    require(z > 0.0, f"{where}: Dutch roll unstable (wn {wn:.3f}, zeta {z:.4f})")
    require(ro.real < -0.3, f"{where}: roll subsidence too slow ({ro.real:.3f} 1/s)")
    if spi.real > 0:
        require(math.log(2) / spi.real > 20.0, f"{where}: spiral time to double {math.log(2) / spi.real:.1f} s")


def classical_models(spec, trim):
    """Nelson's (Flight Stability and Automatic Control, ch. 4 and 5) small-perturbation
    state-space in stability axes, from the file's coefficients at the trim point.
    Longitudinal x = [du, dw, dq, dtheta]; lateral x = [dbeta, dp, dr, dphi]."""
    fm = FlexModel(spec)
    x0, u0 = trim["x"], trim["u"]
    m, S, c, b = fm.m, fm.S, fm.c, fm.b
    V = np.linalg.norm(x0[6:9])
    a0 = math.atan2(x0[8], x0[6])
    h = -x0[2]
    rho, a_snd, _, _ = atmosphere(h)
    q = 0.5 * rho * V * V
    ae = spec["aero"]

    def coef(name, **kw):
        vars_ = dict(alpha=a0, beta=0.0, mach=V / a_snd, altitude=h, airspeed=V, qbar=q,
                     p_hat=0.0, q_hat=0.0, r_hat=0.0, elevator=u0["elevator"], aileron=0.0,
                     rudder=0.0)
        vars_.update(kw)
        return coef_eval(ae[name], vars_)

    def dcoef(name, var, hstep=1e-6):
        base = dict(alpha=a0, beta=0.0, p_hat=0.0, q_hat=0.0, r_hat=0.0, mach=V / a_snd)
        p, mn = dict(base), dict(base)
        p[var] += hstep
        mn[var] -= hstep
        return (coef(name, **p) - coef(name, **mn)) / (2 * hstep)

    CL0, CD0 = coef("CL"), coef("CD")
    CLa, CDa, Cma = dcoef("CL", "alpha"), dcoef("CD", "alpha"), dcoef("Cm", "alpha")
    CLq, Cmq = dcoef("CL", "q_hat"), dcoef("Cm", "q_hat")
    CDM = dcoef("CD", "mach")
    M0 = V / a_snd
    # thrust: T(h, M) at fixed throttle; dT/du through Mach
    e_list = fm.engines
    thr = u0["throttle"]

    def thrust_at(mach):
        return sum(thr * e["max_thrust_n"] * table_eval(e["thrust_table"], dict(altitude=h, mach=mach))
                   for e in e_list)

    T = thrust_at(M0)
    Tu = (thrust_at(M0 + 1e-5) - thrust_at(M0 - 1e-5)) / 2e-5 / a_snd
    zT = float(np.mean([fm.points[e["point"]][2] for e in e_list]))
    # stability-axis inertias
    ca, sa = math.cos(a0), math.sin(a0)
    Rsb = np.array([[ca, 0, sa], [0, 1, 0], [-sa, 0, ca]])
    Is = Rsb @ fm.I @ Rsb.T
    Ix, Iy, Iz, Ixz = Is[0, 0], Is[1, 1], Is[2, 2], -Is[0, 2]
    Xu = -(2 * CD0 + M0 * CDM) * q * S / (m * V) + Tu / m
    Xw = -(CDa - CL0) * q * S / (m * V)
    Zu = -(2 * CL0) * q * S / (m * V)
    Zw = -(CLa + CD0) * q * S / (m * V)
    Zq = -CLq * q * S * c / (2 * m * V)
    Mu = zT * Tu / Iy
    Mw = Cma * q * S * c / (Iy * V)
    Mq = Cmq * q * S * c * c / (2 * Iy * V)
    A_lon = np.array([[Xu, Xw, 0.0, -G0],
                      [Zu, Zw, V + Zq, 0.0],
                      [Mu, Mw, Mq, 0.0],
                      [0.0, 0.0, 1.0, 0.0]])
    # lateral (coefficients in body axes, rotated to stability axes)
    d = lambda n, v: dcoef(n, v)
    CYb, Clb, Cnb = d("CY", "beta"), d("Cl", "beta"), d("Cn", "beta")
    Clp, Cnp, Clr, Cnr = d("Cl", "p_hat"), d("Cn", "p_hat"), d("Cl", "r_hat"), d("Cn", "r_hat")
    # body -> stability axes: Cl_s = Cl ca + Cn sa, Cn_s = Cn ca - Cl sa; rates likewise
    def to_s(cl_, cn_):
        return cl_ * ca + cn_ * sa, cn_ * ca - cl_ * sa
    Clb_s, Cnb_s = to_s(Clb, Cnb)
    Clp_b, Cnp_b = to_s(Clp, Cnp)
    Clr_b, Cnr_b = to_s(Clr, Cnr)
    # p_s = p ca + r sa, r_s = r ca - p sa  =>  d/dp_s = ca d/dp + sa d/dr ...
    Clp_s = ca * Clp_b + sa * Clr_b
    Clr_s = -sa * Clp_b + ca * Clr_b
    Cnp_s = ca * Cnp_b + sa * Cnr_b
    Cnr_s = -sa * Cnp_b + ca * Cnr_b
    Yb = q * S * CYb / m
    Lb, Lp, Lr = q * S * b * Clb_s / Ix, q * S * b * b * Clp_s / (2 * Ix * V), q * S * b * b * Clr_s / (2 * Ix * V)
    Nb, Np, Nr = q * S * b * Cnb_s / Iz, q * S * b * b * Cnp_s / (2 * Iz * V), q * S * b * b * Cnr_s / (2 * Iz * V)
    den = 1 - Ixz * Ixz / (Ix * Iz)
    prime = lambda L_, N_: ((L_ + Ixz / Ix * N_) / den, (N_ + Ixz / Iz * L_) / den)
    Lb_, Nb_ = prime(Lb, Nb)
    Lp_, Np_ = prime(Lp, Np)
    Lr_, Nr_ = prime(Lr, Nr)
    A_lat = np.array([[Yb / V, 0.0, -1.0, G0 / V],
                      [Lb_, Lp_, Lr_, 0.0],
                      [Nb_, Np_, Nr_, 0.0],
                      [0.0, 1.0, 0.0, 0.0]])
    return A_lon, A_lat


LON_STATES = ["z_n", "theta", "u", "w", "q"]
LAT_STATES = ["phi", "v", "p", "r"]


def numeric_blocks(fm, trim):
    """Eigenvalues of the longitudinal and lateral blocks of the numerical Jacobian."""
    A = fm.jacobian(trim["x"], trim["u"])
    names = fm.names()
    sym_modes = [m["name"] for m in fm.modes if m["symmetry"] == "symmetric"]
    anti_modes = [m["name"] for m in fm.modes if m["symmetry"] == "antisymmetric"]
    lon = LON_STATES + [f"eta.{n}" for n in sym_modes] + [f"eta_dot.{n}" for n in sym_modes] \
        + [f"thrust.{e['name']}" for e in fm.engines]
    lat = LAT_STATES + [f"eta.{n}" for n in anti_modes] + [f"eta_dot.{n}" for n in anti_modes]
    il = [names.index(s) for s in lon]
    ia = [names.index(s) for s in lat]
    cross = max(np.max(np.abs(A[np.ix_(il, ia)])), np.max(np.abs(A[np.ix_(ia, il)])))
    scale = np.max(np.abs(A))
    require(cross < 1e-6 * scale, f"longitudinal/lateral coupling at a symmetric trim: {cross}")
    return A, np.linalg.eigvals(A[np.ix_(il, il)]), np.linalg.eigvals(A[np.ix_(ia, ia)]), lon, lat


def split_rigid_elastic(lams, f_split=0.7):
    """Eigenvalues below 2 pi f_split rad/s (and engine lags) are rigid-body; the rest elastic."""
    rigid = [l for l in lams if abs(l) < 2 * math.pi * f_split]
    elastic = [l for l in lams if abs(l) >= 2 * math.pi * f_split]
    return rigid, elastic


def drop_engine_lag(lams):
    """Remove the real eigenvalues of the spool lags (near -1/tau) from a longitudinal set."""
    out = list(lams)
    for _ in range(len(ENGINE_Y)):
        k = int(np.argmin([abs(l - (-1 / ENGINE_SPOOL_TAU)) if abs(l.imag) < 1e-6 else 1e9 for l in out]))
        if abs(out[k].imag) < 1e-6 and abs(out[k] + 1 / ENGINE_SPOOL_TAU) < 0.3:
            out.pop(k)
    return out


def do_trim(spec):
    fm = FlexModel(spec)
    x, u, z = fm.trim_level()
    return dict(x=x, u=u, alpha=z[0], elevator=z[1], throttle=z[2], eta=list(z[3:])), fm


def flutter_sweep(spec, factors):
    """Elastic modes with quasi-steady FF aerodynamics only (rigid-body motion held), along a
    true-airspeed sweep at the default density: M eta'' + (C - qbar b/V A1) eta' + (K - qbar A0)
    eta = 0. Returns (factor of the default TAS, min damping ratio, unstable?) per speed."""
    fm = FlexModel(spec)
    rho = atmosphere(ALT)[0]
    g = spec["gaf"]
    names = fm.mode_names
    ri = [g["outputs"].index(n) for n in names]
    ci = [g["inputs"].index(n) for n in names]
    A0 = np.array(g["quasi_steady"]["a0"])[np.ix_(ri, ci)]
    A1 = np.array(g["quasi_steady"]["a1"])[np.ix_(ri, ci)]
    b = g["reference_semichord_m"]
    Mm = np.diag(fm.mgen)
    Km = np.diag(fm.mgen * fm.omega**2)
    Cm = np.diag(2 * fm.mgen * fm.zeta * fm.omega)
    out = []
    for f in factors:
        V = f * TAS
        q = 0.5 * rho * V * V
        n = len(names)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        Minv = np.linalg.inv(Mm)
        A[n:, :n] = -Minv @ (Km - q * A0)
        A[n:, n:] = -Minv @ (Cm - q * b / V * A1)
        lam = np.linalg.eigvals(A)
        zmin = min(-l.real / abs(l) for l in lam)
        out.append((f, zmin, bool(np.max(lam.real) > 0), lam))
    return out


def qbar_sweep(spec, altitudes):
    """Coupled rigid + elastic + aero model trimmed at the default TAS at lower altitudes
    (higher dynamic pressure): largest real part of the elastic eigenvalues and of the
    short period."""
    out = []
    for h in altitudes:
        fm = FlexModel(spec)
        x, u, z = fm.trim_level(h=h, v=TAS)
        tr = dict(x=x, u=u)
        _, lon, lat, _, _ = numeric_blocks(fm, tr)
        rho = atmosphere(h)[0]
        q = 0.5 * rho * TAS * TAS
        _, el_lon = split_rigid_elastic(lon)
        _, el_lat = split_rigid_elastic(lat)
        el = el_lon + el_lat
        lmin = min(el, key=lambda l: -l.real / abs(l))
        wing = [l for l in el if l.imag > 0]
        lb = min(wing, key=lambda l: abs(abs(l) - 2 * math.pi * fm.modes[0]["frequency_hz"]))
        out.append(dict(altitude=h, qbar=q, zeta_min=-lmin.real / abs(lmin), f_min=abs(lmin) / (2 * math.pi),
                        lam_max=max(l.real for l in el), alpha=z[0],
                        zeta_first=-lb.real / abs(lb), f_first=abs(lb) / (2 * math.pi)))
    return out


def static_flexible_derivatives(spec, trim):
    """Quasi-static (residualised) derivatives of the flexible aircraft at the trim point:
    CL_alpha, Cm_alpha (alpha perturbed) and Cl_da (aileron perturbed), with eta solved from
    eta'' = 0 at zero rates, against the same with eta frozen at its trim value (rigid)."""
    fm = FlexModel(spec)
    x0, u0 = trim["x"], trim["u"]
    nm = fm.nm
    V = np.linalg.norm(x0[6:9])
    a0 = math.atan2(x0[8], x0[6])

    def loads(da, dail, flexible=True):
        x = x0.copy()
        u = dict(u0)
        u["aileron"] = u.get("aileron", 0.0) + dail
        a = a0 + da
        x[6], x[8] = V * math.cos(a), V * math.sin(a)
        if flexible:
            for _ in range(30):
                dx = fm.deriv(x, u)
                r = dx[12 + nm:12 + 2 * nm]
                if np.max(np.abs(r)) < 1e-12:
                    break
                J = np.zeros((nm, nm))
                for j in range(nm):
                    xp = x.copy()
                    xp[12 + j] += 1e-6
                    J[:, j] = (fm.deriv(xp, u)[12 + nm:12 + 2 * nm] - r) / 1e-6
                x[12:12 + nm] -= np.linalg.solve(J, r)
        o = {}
        fm.deriv(x, u, o)
        lift_dir = np.array([math.sin(a), 0.0, -math.cos(a)])
        return np.dot(o["f_aero"], lift_dir), o["m_aero"], o["qbar"]

    h = 1e-4
    S, c, b = fm.S, fm.c, fm.b
    out = {}
    for tag, flex in (("flex", True), ("rigid", False)):
        Lp, Mp, q = loads(h, 0.0, flex)
        Lm, Mn, _ = loads(-h, 0.0, flex)
        out[f"CLa_{tag}"] = (Lp - Lm) / (2 * h * q * S)
        out[f"Cma_{tag}"] = (Mp[1] - Mn[1]) / (2 * h * q * S * c)
        _, Rp, _ = loads(0.0, h, flex)
        _, Rm, _ = loads(0.0, -h, flex)
        out[f"Clda_{tag}"] = (Rp[0] - Rm[0]) / (2 * h * q * S * b)
    return out


def roskam_inertia():
    """Roskam (Airplane Design Part V) radii-of-gyration estimate Ixx = m (b Rx / 2)^2,
    Iyy = m (L Ry / 2)^2, Izz = m ((b + L)/2 Rz / 2)^2, with the nondimensional radii derived
    from the Boeing 747 (NASA CR-2144)."""
    mm = B747_MASS["W_lb"] * LB
    b7, l7 = B747_MASS["b_ft"] * FT, B747_MASS["L_ft"] * FT
    rx = 2 / b7 * math.sqrt(B747_MASS["Ix"] * SLUG_FT2 / mm)
    ry = 2 / l7 * math.sqrt(B747_MASS["Iy"] * SLUG_FT2 / mm)
    rz = 2 / ((b7 + l7) / 2) * math.sqrt(B747_MASS["Iz"] * SLUG_FT2 / mm)
    m, b, L = MASS_TOTAL, WING["b"], FUS_L
    return dict(Rx=rx, Ry=ry, Rz=rz, Ixx=m * (b * rx / 2) ** 2, Iyy=m * (L * ry / 2) ** 2,
                Izz=m * ((b + L) / 2 * rz / 2) ** 2)


def compare_747(d):
    mine = dict(CLa=d["CLa"], Cma=d["Cma"], CLq=d["CLq"], Cmq=d["Cmq"], CLde=d["CLde"],
                Cmde=d["Cmde"], CYb=d["CYb"], Clb=d["Clb"], Cnb=d["Cnb"], Clp=d["Clp"],
                Cnp=d["Cnp"], Clr=d["Clr"], Cnr=d["Cnr"], Clda=d["Clda"], Cnda=d["Cnda"],
                CYdr=d["CYdr"], Cldr=d["Cldr"], Cndr=d["Cndr"])
    ref = dict(B747_LON)
    ref["Cmq"] = B747_LON["Cmq"] + B747_LON["Cmad"]  # alpha-dot folded into q, like ours
    ref["CLq"] = B747_LON["CLq"] + B747_LON["CLad"]
    ref.update(B747_LAT)
    rows = []
    for k, v in mine.items():
        r = ref[k]
        ratio = v / r
        checked = k not in ("Cnda", "Cldr")  # sign conventions / axes differ in the source
        if checked:
            require(1 / 3.5 <= ratio <= 3.5, f"{k} = {v:.4f} is implausible against the 747 ({r})")
        rows.append((k, v, r, ratio, checked))
    return rows


# =============================================================================================
# 10. Writers: TOML and YAML from the same dict (floats by repr, so they round-trip exactly)
# =============================================================================================


def fmt_float(x):
    x = float(x)
    require(math.isfinite(x), "non-finite float")
    r = repr(x)
    if "e" in r:
        mant, exp = r.split("e")
        if "." not in mant:
            mant += ".0"
        r = mant + "e" + exp
    elif "." not in r:
        r += ".0"
    return r


def fmt_scalar(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return fmt_float(v)
    if isinstance(v, str):
        import json
        return json.dumps(v, ensure_ascii=True)
    raise TypeError(type(v))


def is_scalar(v):
    return isinstance(v, (bool, float, str))


def is_flat_list(v):
    return isinstance(v, list) and all(is_scalar(x) for x in v)


def is_matrix(v):
    return isinstance(v, list) and len(v) > 0 and all(is_flat_list(r) for r in v)


def inline_dict_ok(v):
    """Small dicts of scalars / short flat lists go inline ({ ... } in TOML)."""
    if not (isinstance(v, dict) and len(v) <= 3):
        return False
    if not all(is_scalar(x) or (is_flat_list(x) and len(x) <= 3) for x in v.values()):
        return False
    return sum(len(str(x)) for x in v.values()) < 160


def flow_list(v, per_line=None, indent=""):
    """[a, b, ...]; long lists wrapped, continuation lines and the closing bracket indented
    deeper than the key (valid in TOML and in YAML flow context), no trailing comma."""
    items = [fmt_scalar(x) for x in v]
    if per_line is None or len(items) <= per_line:
        return "[" + ", ".join(items) + "]"
    chunks = [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
    return "[\n" + ",\n".join(indent + "    " + c for c in chunks) + "\n" + indent + "  ]"


def toml_dumps(spec, header, row_comments):
    out = [("# " + line).rstrip() for line in header.splitlines()]

    def value(k, v, path):
        if is_scalar(v):
            return fmt_scalar(v)
        if is_flat_list(v):
            return flow_list(v, per_line=6)
        if is_matrix(v):
            comments = row_comments.get(path + k, [None] * len(v))
            rows = []
            for r, cmt in zip(v, comments):
                if cmt:
                    rows.append(f"  # {cmt}")
                rows.append("  " + flow_list(r) + ",")
            return "[\n" + "\n".join(rows) + "\n]"
        if inline_dict_ok(v):
            return "{ " + ", ".join(f"{kk} = {value(kk, vv, path)}" for kk, vv in v.items()) + " }"
        raise TypeError(k)

    def table(path, d):
        simple = [(k, v) for k, v in d.items() if not (isinstance(v, dict) and not inline_dict_ok(v))
                  and not (isinstance(v, list) and v and isinstance(v[0], dict))]
        for k, v in simple:
            out.append(f"{k} = {value(k, v, path)}")
        for k, v in d.items():
            if isinstance(v, dict) and not inline_dict_ok(v):
                out.append("")
                out.append(f"[{path}{k}]")
                table(f"{path}{k}.", v)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    out.append("")
                    out.append(f"[[{path}{k}]]")
                    table(f"{path}{k}.", item)

    table("", spec)
    return "\n".join(out) + "\n"


def yaml_dumps(spec, header, row_comments):
    out = [("# " + line).rstrip() for line in header.splitlines()]

    def emit(d, indent, path):
        pad = " " * indent
        for k, v in d.items():
            if is_scalar(v):
                out.append(f"{pad}{k}: {fmt_scalar(v)}")
            elif is_flat_list(v):
                out.append(f"{pad}{k}: {flow_list(v, per_line=6, indent=pad)}")
            elif is_matrix(v):
                out.append(f"{pad}{k}:")
                comments = row_comments.get(path + k, [None] * len(v))
                for r, cmt in zip(v, comments):
                    if cmt:
                        out.append(f"{pad}  # {cmt}")
                    out.append(f"{pad}  - {flow_list(r)}")
            elif isinstance(v, dict):
                out.append(f"{pad}{k}:")
                emit(v, indent + 2, f"{path}{k}.")
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                out.append(f"{pad}{k}:")
                for item in v:
                    out.append(f"{pad}  -")
                    emit(item, indent + 4, f"{path}{k}.")
            elif isinstance(v, list) and not v:
                out.append(f"{pad}{k}: []")
            else:
                raise TypeError(k)

    emit(spec, 0, "")
    return "\n".join(out) + "\n"


def yaml_loads_subset(text):
    """Reader for exactly the YAML subset yaml_dumps writes (block mappings, block sequences of
    mappings written as '-' on its own line, flow sequences of scalars, double-quoted strings,
    plain floats, comments), used to validate the YAML file without PyYAML."""
    import json
    lines = []
    for raw in text.splitlines():
        s = raw.rstrip()
        if not s.strip() or s.strip().startswith("#"):
            continue
        lines.append((len(s) - len(s.lstrip(" ")), s.strip()))
    pos = 0

    def scalar(tok):
        tok = tok.strip()
        if tok.startswith('"'):
            return json.loads(tok)
        if tok in ("true", "false"):
            return tok == "true"
        return float(tok)

    def flow(tok):
        inner = tok.strip()[1:-1].strip()
        if not inner:
            return []
        parts, depth, cur, instr = [], 0, "", False
        for ch in inner:
            if ch == '"':
                instr = not instr
            if ch == "," and not instr:
                parts.append(cur)
                cur = ""
            else:
                cur += ch
        if cur.strip():
            parts.append(cur)
        return [scalar(p) for p in parts if p.strip()]

    def block(indent):
        nonlocal pos
        if lines[pos][1].startswith("- ") or lines[pos][1] == "-":
            seq = []
            while pos < len(lines) and lines[pos][0] == indent and (lines[pos][1] == "-" or lines[pos][1].startswith("- ")):
                tok = lines[pos][1]
                pos += 1
                if tok == "-":
                    seq.append(block(lines[pos][0]))
                else:
                    seq.append(flow(tok[2:]))
            return seq
        d = {}
        while pos < len(lines) and lines[pos][0] == indent:
            tok = lines[pos][1]
            key, _, rest = tok.partition(":")
            rest = rest.strip()
            pos += 1
            if rest == "":
                d[key] = block(lines[pos][0])
            elif rest.startswith("["):
                buf = rest
                while not buf.rstrip().endswith("]"):
                    buf += " " + lines[pos][1]
                    pos += 1
                d[key] = flow(buf)
            else:
                d[key] = scalar(rest)
        return d

    return block(lines[0][0])


HEADER_COMMON = """\
{title}

GENERATED FILE - do not edit by hand. Regenerate with:  python3 aircraft/generate.py
(numpy only; deterministic). Sources, methods and the check results: aircraft/README.md.

Generic four-engine long-range transport of the A340-300 / 747 class (cf. the DLR example,
Looye, AIAA-99-4192). 260 t, S = 380 m^2, b = 60 m, MAC = 7.19 m. Default / initial condition:
10,000 m, 240 m/s TAS (Mach 0.80), roughly trimmed by the generator (flexair trims exactly).

Units: SI; angles in rad except keys ending in _deg; nondimensional rates p_hat = p b/2V,
q_hat = q c/2V, r_hat = r b/2V; GAF rate inputs p_nd = p b_ref/V etc. with b_ref = c/2.
Frame: body axes (x forward, y right, z down), origin at the CG; the aero reference point is
the CG (30 % MAC). Ixz = +integral(x z dm) (JSBSim convention).
Controls: elevator trailing edge down > 0 (nose down); aileron: right trailing edge up > 0
(right wing down, Cl > 0); rudder trailing edge left > 0 (side force right, nose left);
one shared throttle (0..1) for both engine pairs.
Loads model: aerodynamic zones [[aero.zones]] (wing inboard / outboard per side, each
horizontal-tail half, fin; gust penetration and the station sums), lumped masses [[masses]]
(groups of the beam model's nodes at the mass_* points, summing to the aircraft's mass) and
four force-summation stations [[stations]]: wing_root_r, wing_mid_r (axes along the elastic
axis: mx bending, my torsion), htp_root_r, fuselage_wing (aft of the wing box, body axes).
Engines: engine_inner / engine_outer each model a symmetric PAIR (2 x 151 kN) acting at the
centre-plane point with the pair's x and z; their mode shapes are the right engine's x/z
translation and pitch rotation for symmetric modes and zero for antisymmetric ones.
"""

HEADER_FLEX = """\
Modes: free-free 3-D beam FE (mean axes), eta scaled so that the largest nodal translation of
the mode is 1 m (shapes in m and rad per unit eta; generalized masses in kg); structural
damping ratio 0.02. GAF: quasi-steady strip theory, Q = qbar (A0 xi + b/V A1 xi'), rows
fx fy fz (N, body) mx my mz (N m, about the CG) and modes, columns alpha beta p_nd q_nd r_nd,
surfaces (rad), modes and the zones' gust angles gust_w.ZONE, gust_v.ZONE (A0 only); rigid
rows x rigid/control/gust columns are zero (that part is the coefficient build-up and the zones). Lift at zero alpha (CL0) is not a GAF input, so the static eta of a trim
reflects only the alpha-, control- and rate-proportional air loads and the thrust.
"""


def write_outputs(spec_flex, spec_rigid):
    rc = {"gaf.quasi_steady.a0": spec_flex["gaf"]["outputs"],
          "gaf.quasi_steady.a1": spec_flex["gaf"]["outputs"]}
    hdr_f = HEADER_COMMON.format(title="flexair example aircraft `transport` (flexible)") + HEADER_FLEX
    hdr_r = HEADER_COMMON.format(title="flexair example aircraft `transport_rigid` (rigid body only: "
                                       "no modes, no GAF; points and sensors kept)")
    files = {
        "transport.toml": toml_dumps(spec_flex, hdr_f, rc),
        "transport.yaml": yaml_dumps(spec_flex, hdr_f, rc),
        "transport_rigid.toml": toml_dumps(spec_rigid, hdr_r, {}),
    }
    # validation: read back and compare with the dict
    require(tomllib.loads(files["transport.toml"]) == spec_flex, "transport.toml does not round-trip")
    require(tomllib.loads(files["transport_rigid.toml"]) == spec_rigid, "transport_rigid.toml does not round-trip")
    require(yaml_loads_subset(files["transport.yaml"]) == spec_flex, "transport.yaml does not round-trip")
    try:
        import yaml  # optional cross-check with an independent parser
        require(yaml.safe_load(files["transport.yaml"]) == spec_flex, "PyYAML reads transport.yaml differently")
        print("  transport.yaml also verified with PyYAML")
    except ImportError:
        pass
    if not CHECK_ONLY:
        for name, text in files.items():
            with open(os.path.join(HERE, name), "w", encoding="utf-8") as f:
                f.write(text)
            print(f"  wrote aircraft/{name} ({len(text)} bytes)")
    return files


# =============================================================================================
# 11. Report (printed, and written into the generated section of aircraft/README.md)
# =============================================================================================

README_BEGIN = "<!-- BEGIN GENERATED by aircraft/generate.py: do not edit this section by hand -->"
README_END = "<!-- END GENERATED -->"


def fmt_eig(lam):
    wn, z = eig_summary(lam)
    if abs(lam.imag) > 1e-9:
        return f"{lam.real:.4f} ± {abs(lam.imag):.4f}i", f"{wn:.4f}", f"{z:.3f}", f"{2 * math.pi / abs(lam.imag):.1f} s period"
    tc = -1 / lam.real if lam.real != 0 else float("inf")
    txt = f"time constant {tc:.2f} s" if lam.real < 0 else f"time to double {math.log(2) / lam.real:.1f} s"
    return f"{lam.real:.4f}", f"{wn:.4f}", "-", txt


def report(r):
    L = []
    info, d = r["info"], r["info"]["d"]
    sf, sr = r["spec_flex"], r["spec_rigid"]
    L.append("### Key numbers (as written to the files)")
    L.append("")
    L.append("| quantity | value |")
    L.append("| --- | --- |")
    m = sf["mass"]
    ro = r["roskam"]
    L.append(f"| mass | {m['mass_kg']:.0f} kg |")
    L.append(f"| S, b, MAC | {sf['reference']['area_m2']} m², {sf['reference']['span_m']} m, {sf['reference']['chord_m']:.4f} m |")
    L.append(f"| wing apex (LE at centreline) | {info['x_le0']:.3f} m aft of the nose; CG {-info['cg'][0]:.3f} m aft of the nose, {info['cg'][2]:.3f} m below the fuselage axis (30 % MAC) |")
    for k, key in (("Ixx", "ixx_kg_m2"), ("Iyy", "iyy_kg_m2"), ("Izz", "izz_kg_m2")):
        L.append(f"| {k} (beam model) / Roskam estimate | {m['inertia'][key]:.4e} / {ro[k]:.4e} kg m² ({m['inertia'][key] / ro[k] - 1:+.0%}) |")
    L.append(f"| Ixz | {m['inertia']['ixz_kg_m2']:.4e} kg m² |")
    st = info["st"]
    counts = {k: len(v) for k, v in st.member_nodes.items()}
    L.append(f"| fuselage group mass (the remainder) | {info['m_fus_group']:.0f} kg |")
    L.append(f"| beam model | {len(st.pos)} nodes ({len(st.slaves)} rigidly linked), {len(st.elems)} elements; nodes per member: "
             + ", ".join(f"{k} {v}" for k, v in counts.items()) + " (wing and tail roots shared) |")
    L.append(f"| Roskam radii used (from the 747) | R̄x = {ro['Rx']:.3f}, R̄y = {ro['Ry']:.3f}, R̄z = {ro['Rz']:.3f} |")
    fl = info["flight"]
    L.append(f"| default condition | {ALT:.0f} m, {TAS:.0f} m/s TAS, Mach {fl['mach']:.4f}, q̄ = {fl['qbar']:.1f} Pa, ρ = {fl['rho']:.5f} kg/m³ |")
    tr, tf = r["trim_rigid"], r["trim_flex"]
    L.append(f"| trim, rigid file | α = θ = {tr['alpha'] / DEG:.3f}°, elevator {tr['elevator'] / DEG:.3f}°, throttle {tr['throttle']:.4f} |")
    L.append(f"| trim, flexible file | α = θ = {tf['alpha'] / DEG:.3f}°, elevator {tf['elevator'] / DEG:.3f}°, throttle {tf['throttle']:.4f} |")
    L.append(f"| horizontal-tail incidence (chosen for a -0.5° trim elevator) | {d['i_h'] / DEG:.3f}° |")
    L.append(f"| static margin (rigid) | {-d['Cma'] / d['CLa']:.3f} MAC |")
    sd = r["static_flex"]
    L.append(f"| quasi-static CL_α, Cm_α rigid → flexible | {sd['CLa_rigid']:.3f} → {sd['CLa_flex']:.3f}, {sd['Cma_rigid']:.3f} → {sd['Cma_flex']:.3f} /rad |")
    L.append(f"| quasi-static aileron power Cl_δa rigid → flexible | {sd['Clda_rigid']:.4f} → {sd['Clda_flex']:.4f} /rad ({sd['Clda_flex'] / sd['Clda_rigid']:.0%} effective) |")
    L.append("")
    L.append("### Elastic modes (free-free, mean axes; η scaled to a largest nodal translation of 1 m)")
    L.append("")
    L.append("| name | f [Hz] | symmetry | generalized mass [kg] | strain energy |")
    L.append("| --- | --- | --- | --- | --- |")
    for md, k in zip(sf["modes"], info["kept"]):
        en = ", ".join(f"{a} {b:.0%}" for a, b in k["energy"].items())
        L.append(f"| `{md['name']}` | {md['frequency_hz']:.3f} | {md['symmetry']} | {md['generalized_mass_kg']:.1f} | {en} |")
    L.append("")
    L.append("Static η at the flexible trim: " + ", ".join(f"`{n}` {v:+.4f}" for n, v in sf["initial"]["eta"].items()) + ".")
    L.append("")
    L.append("Other elastic modes of the beam model below 10 Hz (not kept): " +
             ", ".join(f"{mm['freq']:.2f} Hz ({mm['sym']})" for mm in info["modes_all"]
                       if mm["freq"] < 10.0 and not any(abs(mm["freq"] - k["freq"]) < 1e-9 for k in info["kept"])) + ".")
    L.append("")
    L.append("### Rigid-body modes at the default condition")
    L.append("")
    L.append("Numerical linearization of the Python mirror of flexair's equations (body axes, altitude and")
    L.append("engine spool states included) at the generator's trim; classical = Nelson's stability-axis")
    L.append("4-state models built from the same coefficients.")
    L.append("")
    L.append("| mode | model | eigenvalue [1/s] | ω_n [rad/s] | ζ | |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for mode in ("short_period", "phugoid", "dutch_roll", "roll", "spiral"):
        for label, key in (("rigid file", "rigid_modes"), ("classical (rigid)", "classical_modes"),
                           ("flexible file", "flex_modes")):
            lam = r[key][mode]
            e, wn, z, extra = fmt_eig(lam)
            L.append(f"| {mode.replace('_', ' ')} | {label} | {e} | {wn} | {z} | {extra} |")
    L.append("")
    L.append("### Aeroelastic stability")
    L.append("")
    L.append("Elastic eigenvalues of the coupled rigid + elastic + GAF model at the default condition:")
    L.append("")
    L.append("| eigenvalue [1/s] | f [Hz] | ζ |")
    L.append("| --- | --- | --- |")
    for lam in sorted(r["flex_elastic"], key=abs):
        if lam.imag > 0:
            wn, z = eig_summary(lam)
            L.append(f"| {lam.real:.4f} ± {lam.imag:.4f}i | {wn / (2 * math.pi):.3f} | {z:.4f} |")
    L.append("")
    L.append("Coupled model trimmed at 240 m/s TAS at lower altitudes (higher dynamic pressure):")
    L.append("")
    L.append(f"| altitude [m] | q̄ [Pa] | q̄ / default | α trim [°] | least damped elastic mode: f [Hz], ζ | `{sf['modes'][0]['name']}`: f [Hz], ζ |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for row in r["qsweep"]:
        L.append(f"| {row['altitude']:.0f} | {row['qbar']:.0f} | {row['qbar'] / fl['qbar']:.2f} | {row['alpha'] / DEG:.3f} | "
                 f"{row['f_min']:.3f}, {row['zeta_min']:.4f} | {row['f_first']:.3f}, {row['zeta_first']:.4f} |")
    L.append("")
    L.append("(The least damped mode is the in-plane wing bending, which has almost no aerodynamic damping.)")
    L.append("")
    fs = r["fsweep"]
    onset = next((f for f, z, u, _ in fs if u), None)
    L.append("Elastic modes with FF aerodynamics only (rigid body held), true-airspeed sweep at the")
    L.append(f"default density: least damping ratio {min(z for f_, z, u_, l_ in fs if f_ <= 1.0 + 1e-12):.4f} at or below the default speed; " +
             (f"first instability at {onset:.2f} × 240 m/s." if onset else
              f"no instability up to {fs[-1][0]:.2f} × 240 m/s (q̄ × {fs[-1][0] ** 2:.2f})."))
    L.append("")
    L.append("### Rigid coefficients and the Boeing 747 cross-check")
    L.append("")
    L.append("Per rad and per p_hat, q_hat, r_hat; about the CG. Cm_q and CL_q include the α̇ terms")
    L.append("(the format has no α̇ variable), and so do the 747 values they are compared with.")
    L.append("")
    L.append("| coefficient | this model | 747 reference | ratio |")
    L.append("| --- | --- | --- | --- |")
    for k, v, ref, ratio, checked in r["cmp747"]:
        L.append(f"| {k} | {v:.4f} | {ref:.4f} | {ratio:.2f}{'' if checked else ' (not checked)'} |")
    L.append("")
    L.append(f"Other: CL0 = {d['CL0']:.4f}, Cm0 = {d['Cm0']:.4f}, CD0 = {d['CD0']:.5f} (S_wet = {d['S_wet']:.0f} m²), "
             f"e = {d['e']:.3f}, K = {d['K']:.5f}, dε/dα = {d['dwash']:.3f}, η_v(1+dσ/dβ) = {d['sidewash']:.3f}, "
             f"V_H = {d['V_H']:.3f}, V_V = {d['V_V']:.4f}, l_t = {d['l_t']:.2f} m, l_v = {d['l_v']:.2f} m, z_v = {d['z_v']:.2f} m; "
             f"lift slopes (M {fl['mach']:.2f}): wing {info['aero']['cla_w']:.3f}, wing-body {info['aero']['cla_wb']:.3f}, "
             f"horizontal tail {info['aero']['cla_h']:.3f}, fin {info['aero']['cla_v']:.3f} (effective A {info['aero']['a_eff_v']:.2f}) /rad; "
             f"wave drag at M 0.80: {wave_drag(0.80, fl['CL'])[0]:.5f} (M_dd {wave_drag(0.8, fl['CL'])[1]:.3f}).")
    return "\n".join(L)


def station_loads_1g(spec, trim, qbar):
    """Station loads (station axes) in a level 1 g trim from the spec's numbers: the lumped
    masses' weights at their deflected positions and the zones' lift (docs/loads.md)."""
    alpha, theta = trim["alpha"], trim["alpha"]
    g_b = G0 * np.array([-math.sin(theta), 0.0, math.cos(theta)])
    names = [md["name"] for md in spec.get("modes", [])]
    eta = dict(zip(names, trim["eta"])) if names else {}
    S = spec["reference"]["area_m2"]
    mass = {m["point"]: m["mass_kg"] for m in spec["masses"]}
    zones = {z["name"]: z for z in spec["aero"]["zones"]}
    out = {}
    for sta in spec["stations"]:
        c = np.array(sta["position_m"])
        F, M = np.zeros(3), np.zeros(3)
        for p in sta["points"]:
            r = np.array(spec["points"][p]["position_m"], float)
            for md in spec.get("modes", []):
                r = r + np.array(md["shapes"][p]["translation"]) * eta[md["name"]]
            f = mass[p] * g_b
            F += f
            M += np.cross(r - c, f)
        for zn in sta["zones"]:
            z = zones[zn]
            lift = qbar * S * (z["cl0"] + z["cl_alpha"] * alpha)
            f = np.array([lift * math.sin(alpha), 0.0, -lift * math.cos(alpha)])
            F += f
            M += np.cross(np.array(z["position_m"]) - c, f)
        roll, pitch, yaw = [a * DEG for a in sta.get("axes_deg", [0.0, 0.0, 0.0])]
        rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
        ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
        rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
        c_bs = rz @ ry @ rx
        out[sta["name"]] = (c_bs.T @ F, c_bs.T @ M)
    return out


def loads_report(r):
    L = []
    info, d = r["info"], r["info"]["d"]
    lm, sf = info["loads"], r["spec_flex"]
    L.append("### Loads model: aerodynamic zones, lumped masses, monitoring stations")
    L.append("")
    L.append("Zones (`[[aero.zones]]`; position = the lift-weighted quarter-chord centroid of the zone's strips, "
             f"the wing zones moved {lm['dx_wing']:+.3f} m in x (see *Loads model*); body axes from the CG; "
             "shares of the build-up's slopes, per rad on S):")
    L.append("")
    L.append("| zone | x, y, z [m] | cl_alpha | cy_beta | cl0 | strips |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    for z in sf["aero"]["zones"]:
        n = sum(1 for sp in info["strips"] if sp.zone == z["name"])
        x, y, zz = z["position_m"]
        L.append(f"| `{z['name']}` | {x:.3f}, {y:.3f}, {zz:.3f} | {z['cl_alpha']:.4f} | {z['cy_beta']:.4f} | {z['cl0']:.4f} | {n} |")
    L.append("")
    sz = lambda k: sum(z[k] for z in sf["aero"]["zones"])
    L.append(f"Sums against the build-up: CL_α {sz('cl_alpha'):.4f} = {d['CLa']:.4f}, CL0 {sz('cl0'):.4f} = {d['CL0']:.4f} "
             f"(equal by construction); Cm_α of the zones' lift {lm['cma_zones']:.4f} (at the strips' centroids {lm['cma_strips']:.4f}) "
             f"against the build-up's {d['Cma']:.4f}, which adds the fuselage's Munk moment {d['Cma_fus']:.4f}; "
             f"CY_β {lm['cyb_zones']:.4f} against {d['CYb']:.4f} (the fuselage's {d['CYb_fus']:.4f} is not in a zone). "
             f"The wing zones are split at the mid-wing station, y = {lm['y_mid']:.3f} m.")
    L.append("")
    L.append(f"Lumped masses (`[[masses]]`): {len(lm['masses'])} groups of the beam model's nodes, "
             f"{sum(m['mass_kg'] for m in lm['masses']):.1f} kg in all (= the aircraft's mass):")
    L.append("")
    L.append("| point | mass [kg] | x, y, z [m] |")
    L.append("| --- | --- | --- |")
    for mm in lm["masses"]:
        x, y, z = sf["points"][mm["point"]]["position_m"]
        L.append(f"| `{mm['point']}` | {mm['mass_kg']:.1f} | {x:.3f}, {y:.3f}, {z:.3f} |")
    L.append("")
    L.append("Stations (`[[stations]]`, force summation) and their loads in the flexible file's 1 g trim "
             "(this script's trim and hand sum: weights at the deflected positions plus the zones' lift; "
             "station axes; N and N m):")
    L.append("")
    L.append("| station | cut x, y, z [m] | axes [roll, pitch, yaw] [°] | summed side | fx, fy, fz | mx, my, mz |")
    L.append("| --- | --- | --- | --- | --- | --- |")
    loads = station_loads_1g(sf, r["trim_flex"], info["flight"]["qbar"])
    for sta in sf["stations"]:
        x, y, z = sta["position_m"]
        ax = sta.get("axes_deg", [0.0, 0.0, 0.0])
        F, M = loads[sta["name"]]
        side = ", ".join(f"`{p}`" for p in sta["points"] + sta["zones"])
        L.append(f"| `{sta['name']}` | {x:.3f}, {y:.3f}, {z:.3f} | {ax[0]:.3f}, {ax[1]:.3f}, {ax[2]:.3f} | {side} | "
                 f"{F[0]:.4g}, {F[1]:.4g}, {F[2]:.4g} | {M[0]:.4g}, {M[1]:.4g}, {M[2]:.4g} |")
    return "\n".join(L)


def update_readme(md):
    path = os.path.join(HERE, "README.md")
    if not os.path.exists(path):
        print("  (aircraft/README.md not found: generated section not written)")
        return
    text = open(path, encoding="utf-8").read()
    if README_BEGIN not in text or README_END not in text:
        print("  (aircraft/README.md has no generated-section markers: not updated)")
        return
    a = text.index(README_BEGIN) + len(README_BEGIN)
    b = text.index(README_END)
    new = text[:a] + "\n\n" + md + "\n\n" + text[b:]
    if new != text and not CHECK_ONLY:
        with open(path, "w", encoding="utf-8") as f:
            f.write(new)
        print("  updated the generated section of aircraft/README.md")


# =============================================================================================
# 12. Main
# =============================================================================================


def main():
    np.set_printoptions(linewidth=150, precision=5)
    print("flexair example aircraft generator")
    info = build_model()
    gaf = build_gaf(info)
    d = info["d"]
    require(d["Cma"] < 0, f"not statically stable: Cm_alpha = {d['Cma']}")
    require(d["Cnb"] > 0 and d["Clb"] < 0, "directional / lateral static stability")
    ro = roskam_inertia()
    J = info["J"]
    for k, i in (("Ixx", 0), ("Iyy", 1), ("Izz", 2)):
        require(abs(J[i, i] / ro[k] - 1) < 0.2, f"{k} of the beam model {J[i, i]:.4e} far from Roskam {ro[k]:.4e}")
    for md in info["kept"]:
        require(1.0 <= md["freq"] <= 10.0, f"mode {md['name']} at {md['freq']:.3f} Hz is outside 1-10 Hz")
    names = [m["name"] for m in info["kept"]]
    for needed in ("sym_wing_bending_1", "sym_wing_bending_2", "sym_fuselage_vertical_1", "sym_wing_torsion_1"):
        require(needed in names, f"expected mode {needed} among {names}")
    require(sum(1 for m in info["kept"] if m["sym"] == "anti") >= 1, "need an antisymmetric mode")
    cmp747 = compare_747(d)

    # trims on the files as written (rounded), then the final specs with their initial blocks
    spec_r0 = build_spec(info, gaf, flexible=False)
    tr_r, _ = do_trim(spec_r0)
    spec_rigid = build_spec(info, gaf, trim_rigid=tr_r, flexible=False)
    spec_f0 = build_spec(info, gaf, flexible=True)
    tr_f, _ = do_trim(spec_f0)
    spec_flex = build_spec(info, gaf, trim_flex=tr_f, flexible=True)
    require(spec_rigid["points"] == spec_flex["points"] and spec_rigid["aero"] == spec_flex["aero"],
            "rigid and flexible files must share points and aerodynamics")

    # the initial blocks are trimmed: check the residual on the written numbers
    for spec, tr in ((spec_rigid, tr_r), (spec_flex, tr_f)):
        fm = FlexModel(spec)
        ic = spec["initial"]
        a = ic["alpha_deg"] * DEG
        eta = [ic.get("eta", {}).get(n, 0.0) for n in fm.mode_names]
        x = fm.state(a, ic["theta_deg"] * DEG, eta)
        u = dict(ic["controls"])
        x[12 + 2 * fm.nm:] = fm.commanded_thrust(x, u)
        dx = fm.deriv(x, u)
        require(np.max(np.abs(dx[6:12])) < 1e-6 and (fm.nm == 0 or np.max(np.abs(dx[12 + fm.nm:12 + 2 * fm.nm])) < 1e-5),
                f"{spec['metadata']['name']}: initial condition not trimmed: {dx}")

    # rigid-body modes: rigid file, classical models, flexible file
    fm_r = FlexModel(spec_rigid)
    _, lon, lat, _, _ = numeric_blocks(fm_r, tr_r)
    rigid_modes_ = {**classify_longitudinal(drop_engine_lag(lon)), **classify_lateral(lat)}
    check_rigid_modes(rigid_modes_, "rigid file")
    A_lon, A_lat = classical_models(spec_rigid, tr_r)
    classical_modes = {**classify_longitudinal(np.linalg.eigvals(A_lon)),
                       **classify_lateral(np.linalg.eigvals(A_lat))}
    check_rigid_modes(classical_modes, "classical model")
    for k in ("short_period", "dutch_roll", "roll"):
        a, b = rigid_modes_[k], classical_modes[k]
        require(abs(a - b) < 0.05 * abs(a), f"{k}: numerical {a} and classical {b} disagree")
    fm_f = FlexModel(spec_flex)
    _, lon_f, lat_f, _, _ = numeric_blocks(fm_f, tr_f)
    rig_lon, el_lon = split_rigid_elastic(lon_f)
    rig_lat, el_lat = split_rigid_elastic(lat_f)
    flex_modes = {**classify_longitudinal(drop_engine_lag(rig_lon)), **classify_lateral(rig_lat)}
    check_rigid_modes(flex_modes, "flexible file")
    flex_elastic = el_lon + el_lat
    require(len(flex_elastic) == 2 * len(spec_flex["modes"]), f"elastic eigenvalue count {len(flex_elastic)}")
    require(all(l.real < 0 for l in flex_elastic), "aeroelastic instability at the default condition")
    static_flex = static_flexible_derivatives(spec_flex, tr_f)
    require(static_flex["Cma_flex"] < 0, f"flexible aircraft statically unstable: {static_flex}")

    # dynamic-pressure sweeps
    qsweep = qbar_sweep(spec_flex, [10_000.0, 8_000.0, 6_000.0, 4_000.0, 2_000.0, 0.0])
    for row in qsweep:
        if row["qbar"] <= 1.5 * info["flight"]["qbar"]:
            require(row["lam_max"] < 0, f"aeroelastic instability at q = {row['qbar']:.0f} Pa")
    fsweep = flutter_sweep(spec_flex, [0.25 * k for k in range(1, 9)])
    for f, z, unstable, _ in fsweep:
        if f <= 1.25:
            require(not unstable, f"flutter/divergence (FF only) at {f} x default TAS")

    r = dict(info=info, spec_flex=spec_flex, spec_rigid=spec_rigid, trim_rigid=tr_r, trim_flex=tr_f,
             rigid_modes=rigid_modes_, classical_modes=classical_modes, flex_modes=flex_modes,
             flex_elastic=flex_elastic, qsweep=qsweep, fsweep=fsweep, cmp747=cmp747, roskam=ro,
             static_flex=static_flex)
    md = report(r) + "\n\n" + loads_report(r)
    print(md)
    write_outputs(spec_flex, spec_rigid)
    update_readme(md)
    print("all requirements met")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""flexair against SciPy/NumPy on the same flexible-aircraft ODE (issue 5).

A benchmark harness, not part of the test suite's pass/fail. For each size (5, 20, 100 elastic
modes with 4 Roger lags: 47, 137 and 619 states) it

1. takes the aircraft file from flexair (`compare --dump-toml`; the generator
   `flexair_core::synthetic::aircraft_toml` is not re-implemented here),
2. builds the same right-hand side in NumPy (`Model.rhs` below, the equations of
   crates/flexair-core/src/dynamics.rs for the features the synthetic aircraft uses) and checks
   it against flexair's at two states (`compare --dump-rhs`) before anything is timed,
3. integrates the same initial-value problem (initial state with the first mode displaced by
   eta = 0.05, initial inputs held) with SciPy `solve_ivp` RK45, Radau and BDF at
   rtol = 1e-6, atol = 1e-9, a fixed-step NumPy RK4 loop at 1 ms, and flexair's `dopri5`,
   `radau5a` and `rk4` on the same problem in the same run,
4. compares the trajectories at the sample times and prints the times and ratios.

Run from the repository root:

    cargo build --release -p flexair-core --example compare
    OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/compare/compare.py

Times are the best of a few repetitions of the integration loop only (model set-up, process
start and JSON transfer excluded on both sides).
"""

import os

# Single-threaded BLAS (2-core shared machine); must be set before NumPy is imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
DEG = math.pi / 180.0
RTOL, ATOL = 1e-6, 1e-9
RK4_DT = 1e-3
SAMPLE = 0.1

# ---------------------------------------------------------------------------------------------
# U.S. Standard Atmosphere 1976 (crates/flexair-core/src/atmosphere.rs)

G0 = 9.80665
R0 = 6_356_766.0
M0 = 28.9644
RSTAR = 8314.32
GAMMA = 1.4
R_AIR = RSTAR / M0
H_TOP = 84_852.0
LAYERS = [
    (0.0, 288.15, -0.0065),
    (11_000.0, 216.65, 0.0),
    (20_000.0, 216.65, 0.001),
    (32_000.0, 228.65, 0.0028),
    (47_000.0, 270.65, 0.0),
    (51_000.0, 270.65, -0.0028),
    (71_000.0, 214.65, -0.002),
]
_K = G0 * M0 / RSTAR


def _layer(p_b, t_b, lapse, dh):
    if lapse == 0.0:
        return t_b, p_b * math.exp(-_K * dh / t_b)
    t = t_b + lapse * dh
    return t, p_b * (t_b / t) ** (_K / lapse)


P_BASE = [101_325.0]
for _i in range(1, 7):
    _hb, _tb, _l = LAYERS[_i - 1]
    P_BASE.append(_layer(P_BASE[-1], _tb, _l, LAYERS[_i][0] - _hb)[1])


def atmosphere(h):
    """(density, speed of sound) at geometric altitude h (m)."""
    h = min(max(h, -5000.0), 86_000.0)
    hg = min(max(R0 * h / (R0 + h), -5000.0), H_TOP)
    i = 0
    while i + 1 < len(LAYERS) and hg >= LAYERS[i + 1][0]:
        i += 1
    h_b, t_b, lapse = LAYERS[i]
    t, p = _layer(P_BASE[i], t_b, lapse, hg - h_b)
    return p / (R_AIR * t), math.sqrt(GAMMA * R_AIR * t)


# ---------------------------------------------------------------------------------------------
# The model: the subset of the aircraft format the synthetic aircraft uses (body frame,
# constant-coefficient build-up in wind axes, dynamic modes, first-order actuators, engines
# with spool lag, a Roger GAF with one Mach node). Anything else is rejected, not guessed.

VAR_NAMES = ["alpha", "beta", "mach", "altitude", "airspeed", "qbar", "p_hat", "q_hat", "r_hat"]


def euler_321(roll, pitch, yaw):
    """C_bl of 3-2-1 Euler angles (nalgebra Rotation3::from_euler_angles)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


class Model:
    def __init__(self, spec, state_names, input_names):
        def need(cond, what):
            if not cond:
                raise NotImplementedError(f"compare.py does not implement {what}")

        ref = spec["reference"]
        need(ref.get("frame", "body") == "body", "the structural frame")
        self.area, self.chord, self.span = ref["area_m2"], ref["chord_m"], ref["span_m"]
        mass = spec["mass"]
        cg = np.array(mass["cg_m"], float)
        self.arp = (np.array(ref["aero_reference_point_m"], float) - cg).tolist()
        self.mass = mass["mass_kg"]
        i = mass["inertia"]
        ixy, iyz = i.get("ixy_kg_m2", 0.0), i.get("iyz_kg_m2", 0.0)
        ixz = i.get("ixz_kg_m2", 0.0)
        inertia = np.array(
            [
                [i["ixx_kg_m2"], -ixy, -ixz],
                [-ixy, i["iyy_kg_m2"], -iyz],
                [-ixz, -iyz, i["izz_kg_m2"]],
            ]
        )
        self.inertia = inertia.tolist()
        self.inertia_inv = np.linalg.inv(inertia).tolist()

        ix = {n: k for k, n in enumerate(state_names)}
        self.n = len(state_names)
        self.input_ix = {n: k for k, n in enumerate(input_names)}

        modes = spec.get("modes", [])
        need(all(m.get("treatment", "dynamic") == "dynamic" for m in modes),
             "residualized or truncated modes")
        self.mode_names = [m["name"] for m in modes]
        nk = len(modes)
        self.nk = nk
        omega = np.array([2.0 * math.pi * m["frequency_hz"] for m in modes])
        zeta = np.array([m["damping_ratio"] for m in modes])
        self.gmass = np.array([m["generalized_mass_kg"] for m in modes])
        self.c1 = 2.0 * zeta * omega
        self.c2 = omega * omega
        eta_ix = [ix[f"eta.{n}"] for n in self.mode_names]
        etad_ix = [ix[f"eta_dot.{n}"] for n in self.mode_names]
        need(eta_ix == list(range(13, 13 + nk)) and etad_ix == list(range(13 + nk, 13 + 2 * nk)),
             "a state layout other than flexair's")
        self.eta = slice(13, 13 + nk)
        self.etad = slice(13 + nk, 13 + 2 * nk)

        # Points (body axes relative to the CG) and shapes.
        self.points = {}
        for name, p in spec.get("points", {}).items():
            o = p.get("orientation_deg")
            c_fix = euler_321(*(np.array(o) * DEG)) if o is not None else np.eye(3)
            phi = np.zeros((nk, 3))
            psi = np.zeros((nk, 3))
            for k, m in enumerate(modes):
                sh = m["shapes"][name]
                phi[k] = sh["translation"]
                psi[k] = sh["rotation"]
            self.points[name] = (np.array(p["position_m"], float) - cg, c_fix, phi, psi)

        self.surfaces = []
        for s in spec.get("surfaces", []):
            act = s["actuator"]
            need(act["model"] == "first_order", f"actuator model {act['model']}")
            rl = s.get("rate_limit_deg_s")
            self.surfaces.append(
                (
                    ix[f"surface.{s['name']}"],
                    self.input_ix[s["name"]],
                    s["min_deg"] * DEG,
                    s["max_deg"] * DEG,
                    act["time_constant_s"],
                    rl * DEG if rl is not None else math.inf,
                )
            )
        self.surface_names = [s["name"] for s in spec.get("surfaces", [])]

        self.engines = []
        for e in spec.get("engines", []):
            need("thrust_table" not in e, "engine thrust tables")
            need("spool_time_constant_s" in e, "engines without spool lag")
            axis = np.array(e.get("thrust_axis", [1.0, 0.0, 0.0]), float)
            axis /= np.linalg.norm(axis)
            pos, c_fix, phi, psi = self.points[e["point"]]
            self.engines.append(
                (
                    ix[f"engine.{e['name']}.thrust"],
                    self.input_ix[e.get("throttle", "throttle")],
                    e["max_thrust_n"],
                    e["spool_time_constant_s"],
                    pos.tolist(),
                    (c_fix @ axis).tolist(),  # C_fix a; the elastic rotation is added per call
                    phi,
                    np.ascontiguousarray(np.hstack([phi, psi])),
                )
            )

        # Rigid build-up: coefficient = sum of constant * product of factors.
        aero = spec["aero"]
        need(aero.get("force_axes", "wind") == "wind", "body-axes force coefficients")
        names = VAR_NAMES + self.surface_names

        def coef(key):
            terms = []
            for t in aero.get(key, []):
                need("table" not in t, "tabulated coefficients")
                terms.append((t["constant"], [names.index(f) for f in t.get("factors", [])]))
            return terms

        self.coefs = [coef(k) for k in ["CL", "CD", "CY", "Cl", "Cm", "Cn"]]

        # Roger GAF (one Mach node: weight 1).
        g = spec.get("gaf")
        self.gaf = g is not None
        if not self.gaf:
            return
        need(not g.get("static_consistency", False), "static aeroelastic consistency")
        need("quasi_steady" not in g, "quasi-steady GAFs")
        u = g["unsteady"]
        need(u["kind"] == "roger" and len(u["models"]) == 1, "several Mach nodes / minimum-state")
        md = u["models"][0]
        need("a2" not in md, "apparent-mass (A2) terms")
        self.b = g["reference_semichord_m"]
        rows, cols = g["outputs"], g["inputs"]
        nr, nc = len(rows), len(cols)
        self.nc = nc
        a0 = np.array(md["a0"], float)
        a1 = np.array(md.get("a1", np.zeros((nr, nc))), float)
        lags = [np.array(m, float) for m in md["lag_matrices"]]
        self.betas = np.array(md["lag_roots"], float)
        self.neg_betas = (-self.betas)[:, None]
        nl = len(self.betas)
        # One matrix [A0 | A1 | A3 | A4 | ...] against [xi; (b/V) xi'; z_1 + xi; z_2 + xi; ...].
        self.G = np.ascontiguousarray(np.hstack([a0, a1] + lags))
        lag_ix = [ix[f"lag{l + 1}.{c}"] for l in range(nl) for c in cols]
        l0 = lag_ix[0]
        need(lag_ix == list(range(l0, l0 + nl * nc)), "a lag-state layout other than flexair's")
        self.lag = slice(l0, l0 + nl * nc)
        self.nl = nl
        # Rows: body force / moment components and modal rows.
        comp = {"fx": 0, "fy": 1, "fz": 2, "mx": 0, "my": 1, "mz": 2}
        self.force_rows = [(r, comp[n]) for r, n in enumerate(rows) if n in ("fx", "fy", "fz")]
        self.moment_rows = [(r, comp[n]) for r, n in enumerate(rows) if n in ("mx", "my", "mz")]
        mode_rows = [(r, self.mode_names.index(n)) for r, n in enumerate(rows) if n in self.mode_names]
        need(len(self.force_rows) + len(self.moment_rows) + len(mode_rows) == nr, "GAF outputs")
        self.mode_row_r = np.array([r for r, _ in mode_rows], int)
        self.mode_row_k = np.array([k for _, k in mode_rows], int)
        self.mode_rows_identity = (
            list(self.mode_row_k) == list(range(nk))
            and list(self.mode_row_r) == list(range(nr - nk, nr))
        )
        # Columns: rigid scalars, surfaces (deflection and rate) and modes.
        self.col_alpha = [c for c, n in enumerate(cols) if n == "alpha"]
        self.col_beta = [c for c, n in enumerate(cols) if n == "beta"]
        self.col_rate = [(c, "pqr".index(n[0])) for c, n in enumerate(cols) if n in ("p_nd", "q_nd", "r_nd")]
        self.col_surf = [(c, self.surface_names.index(n)) for c, n in enumerate(cols) if n in self.surface_names]
        mode_cols = [(c, self.mode_names.index(n)) for c, n in enumerate(cols) if n in self.mode_names]
        need(len(self.col_alpha) + len(self.col_beta) + len(self.col_rate) + len(self.col_surf)
             + len(mode_cols) == nc, "GAF inputs")
        self.mode_col_c = np.array([c for c, _ in mode_cols], int)
        self.mode_col_k = np.array([k for _, k in mode_cols], int)
        # Fast path of the synthetic aircraft: the modes are the last columns, in order.
        self.mode_cols_tail = (
            list(self.mode_col_k) == list(range(nk)) and list(self.mode_col_c) == list(range(nc - nk, nc))
        )

    def rhs(self, x, u):
        """dx/dt = f(x, u) (flexair's Evaluator::rhs for this model)."""
        dx = np.empty(self.n)
        u = u.tolist() if isinstance(u, np.ndarray) else u
        s = x[:13].tolist()
        w, qx, qy, qz = s[3], s[4], s[5], s[6]
        nq = math.sqrt(w * w + qx * qx + qy * qy + qz * qz)
        if nq > 0.0:
            a, b, c, d = w / nq, qx / nq, qy / nq, qz / nq
        else:
            a, b, c, d = 1.0, 0.0, 0.0, 0.0
        c00, c01, c02 = 1.0 - 2.0 * (c * c + d * d), 2.0 * (b * c - a * d), 2.0 * (b * d + a * c)
        c10, c11, c12 = 2.0 * (b * c + a * d), 1.0 - 2.0 * (b * b + d * d), 2.0 * (c * d - a * b)
        c20, c21, c22 = 2.0 * (b * d - a * c), 2.0 * (c * d + a * b), 1.0 - 2.0 * (b * b + c * c)
        vu, vv, vw = s[7], s[8], s[9]
        p, q, r = s[10], s[11], s[12]
        h = -s[2]
        rho, a_snd = atmosphere(h)
        g_b = (c20 * G0, c21 * G0, c22 * G0)
        vt = math.sqrt(vu * vu + vv * vv + vw * vw)
        if vt > 1e-9:
            alpha = math.atan2(vw, vu)
            beta = math.asin(min(max(vv / vt, -1.0), 1.0))
        else:
            alpha = beta = 0.0
        qbar = 0.5 * rho * vt * vt
        inv2v = 0.5 / vt if vt > 1e-6 else 0.0
        defl = [float(x[sf[0]]) for sf in self.surfaces]
        var = [
            alpha, beta, vt / a_snd, h, vt, qbar,
            p * self.span * inv2v, q * self.chord * inv2v, r * self.span * inv2v,
        ] + defl
        thrust = [float(x[e[0]]) for e in self.engines]

        # Rigid build-up (wind axes).
        cf = []
        for terms in self.coefs:
            tot = 0.0
            for const, factors in terms:
                v = const
                for f in factors:
                    v *= var[f]
                tot += v
            cf.append(tot)
        cl_, cd_, cy_, croll, cpitch, cyaw = cf
        qs = qbar * self.area
        sa, ca = math.sin(alpha), math.cos(alpha)
        sb, cb = math.sin(beta), math.cos(beta)
        w0, w1, w2 = -cd_, cy_, -cl_
        f = [
            (ca * cb * w0 + -ca * sb * w1 + -sa * w2) * qs,
            (sb * w0 + cb * w1 + 0.0 * w2) * qs,
            (sa * cb * w0 + -sa * sb * w1 + ca * w2) * qs,
        ]
        ar = self.arp
        m = [
            qs * self.span * croll + (ar[1] * f[2] - ar[2] * f[1]),
            qs * self.chord * cpitch + (ar[2] * f[0] - ar[0] * f[2]),
            qs * self.span * cyaw + (ar[0] * f[1] - ar[1] * f[0]),
        ]

        # Modal state and the GAF (A0, A1 and the Roger lags in one product).
        eta = x[self.eta]
        etad = x[self.etad]
        if self.gaf:
            nc, nk = self.nc, self.nk
            bv = self.b / vt if vt > 0.0 else 0.0
            # vec = [xi | (b/V) xi' | z_1 + xi | z_2 + xi | ...], built in place.
            vec = np.empty(self.G.shape[1])
            xi = vec[:nc]
            xid = vec[nc:2 * nc]
            if self.mode_cols_tail:
                xi[nc - nk:] = eta
                np.multiply(etad, bv, out=xid[nc - nk:])
                xid[:nc - nk] = 0.0
            else:
                xid[:] = 0.0
                xi[self.mode_col_c] = eta[self.mode_col_k]
                xid[self.mode_col_c] = bv * etad[self.mode_col_k]
            for col in self.col_alpha:
                xi[col] = alpha
            for col in self.col_beta:
                xi[col] = beta
            for col, j in self.col_rate:
                xi[col] = ((p, q, r)[j] * self.b / vt) if vt > 1e-6 else 0.0
            for col, i in self.col_surf:
                xi[col] = defl[i]
                sf = self.surfaces[i]
                cmd = min(max(u[sf[1]], sf[2]), sf[3])
                xid[col] = bv * min(max((cmd - defl[i]) / sf[4], -sf[5]), sf[5])
            lag_in = vec[2 * nc:].reshape(self.nl, nc)
            np.add(x[self.lag].reshape(self.nl, nc), xi, out=lag_in)
            out = self.G @ vec
            out *= qbar
            # z_l' = -(V/b) beta_l (z_l + xi)
            np.multiply((vt / self.b) * self.neg_betas, lag_in, out=dx[self.lag].reshape(self.nl, nc))
            for rr, i in self.force_rows:
                f[i] += out[rr]
            for rr, i in self.moment_rows:
                m[i] += out[rr]
            if self.mode_rows_identity:
                q_gen = out[len(out) - nk:]
            else:
                q_gen = np.zeros(nk)
                q_gen[self.mode_row_k] += out[self.mode_row_r]
        else:
            q_gen = np.zeros(self.nk)

        # Engines: thrust along the elastically rotated axis (I + [theta x]) C_fix a.
        ft = [0.0, 0.0, 0.0]
        mt = [0.0, 0.0, 0.0]
        for ie, (_, _, _, _, pos, ax, phi, phipsi) in enumerate(self.engines):
            dth = (eta @ phipsi).tolist()  # d = sum phi_k eta_k, theta = sum psi_k eta_k
            th = dth[3:]
            t = thrust[ie]
            fe = [
                (ax[0] + (th[1] * ax[2] - th[2] * ax[1])) * t,
                (ax[1] + (th[2] * ax[0] - th[0] * ax[2])) * t,
                (ax[2] + (th[0] * ax[1] - th[1] * ax[0])) * t,
            ]
            rp = [pos[0] + dth[0], pos[1] + dth[1], pos[2] + dth[2]]
            for k in range(3):
                ft[k] += fe[k]
            mt[0] += rp[1] * fe[2] - rp[2] * fe[1]
            mt[1] += rp[2] * fe[0] - rp[0] * fe[2]
            mt[2] += rp[0] * fe[1] - rp[1] * fe[0]
            q_gen = q_gen + phi @ np.array(fe)  # virtual work phi_k . F

        # Modes.
        dx[self.eta] = etad
        dx[self.etad] = (q_gen - self.gmass * (self.c1 * etad + self.c2 * eta)) / self.gmass

        # Rigid body.
        F = [f[k] + ft[k] for k in range(3)]
        M = [m[k] + mt[k] for k in range(3)]
        mass = self.mass
        vel_dot = [
            F[0] / mass + g_b[0] - (q * vw - r * vv),
            F[1] / mass + g_b[1] - (r * vu - p * vw),
            F[2] / mass + g_b[2] - (p * vv - q * vu),
        ]
        ii = self.inertia
        iw = [ii[k][0] * p + ii[k][1] * q + ii[k][2] * r for k in range(3)]
        rhs_m = [
            M[0] - (q * iw[2] - r * iw[1]),
            M[1] - (r * iw[0] - p * iw[2]),
            M[2] - (p * iw[1] - q * iw[0]),
        ]
        iv = self.inertia_inv
        omega_dot = [iv[k][0] * rhs_m[0] + iv[k][1] * rhs_m[1] + iv[k][2] * rhs_m[2] for k in range(3)]
        corr = 0.5 * (1.0 - (w * w + qx * qx + qy * qy + qz * qz))
        dx[:13] = [
            c00 * vu + c01 * vv + c02 * vw,
            c10 * vu + c11 * vv + c12 * vw,
            c20 * vu + c21 * vv + c22 * vw,
            0.5 * (-qx * p - qy * q - qz * r) + corr * w,
            0.5 * (w * p + qy * r - qz * q) + corr * qx,
            0.5 * (w * q + qz * p - qx * r) + corr * qy,
            0.5 * (w * r + qx * q - qy * p) + corr * qz,
            vel_dot[0], vel_dot[1], vel_dot[2],
            omega_dot[0], omega_dot[1], omega_dot[2],
        ]

        # Actuators (first order, rate limited) and engine spool lag.
        for i, (pos, inp, lo, hi, tau, rl) in enumerate(self.surfaces):
            cmd = min(max(u[inp], lo), hi)
            dx[pos] = min(max((cmd - defl[i]) / tau, -rl), rl)
        for ie, (ixs, inp, tmax, tau, *_) in enumerate(self.engines):
            tc = min(max(u[inp], 0.0), 1.0) * tmax * 1.0
            dx[ixs] = (tc - thrust[ie]) / tau
        return dx

    def rhs_flops(self):
        """Floating-point operations of one RHS in dense arithmetic (multiply and add counted
        separately): the GAF product, the lag inputs and derivatives, modal equations and the
        engine's modal sums (the O(1) rigid-body part is left out)."""
        fl = 2 * self.G.size if self.gaf else 0
        if self.gaf:
            fl += 3 * self.nl * self.nc  # z + xi, then -(V/b) beta (z + xi)
        fl += 6 * self.nk  # modal accelerations
        fl += len(self.engines) * (4 * 3 * self.nk + 2 * 3 * self.nk)  # d, theta; phi . F
        return fl


# ---------------------------------------------------------------------------------------------
# Running flexair


def exe_path(arg):
    if arg:
        return Path(arg)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "examples" / "compare"


def run_rust(exe, *args):
    out = subprocess.run([str(exe), *map(str, args)], check=True, capture_output=True, text=True)
    return out.stdout


def rust_json(exe, *args):
    return json.loads(run_rust(exe, *args))


# ---------------------------------------------------------------------------------------------
# Python integrations


def best_of(fn, reps, budget=6.0):
    """Run fn() up to `reps` times (fewer when one run exceeds budget / reps); return the best
    wall time and the last result."""
    best, res, spent = math.inf, None, 0.0
    for _ in range(reps):
        t0 = time.perf_counter()
        res = fn()
        dt = time.perf_counter() - t0
        best = min(best, dt)
        spent += dt
        if spent + dt > budget:
            break
    return best, res


def numpy_rk4(f, x0, h, n_steps, every):
    x = x0.copy()
    samples = [x.copy()]
    hh = 0.5 * h
    h6 = h / 6.0
    for k in range(1, n_steps + 1):
        k1 = f(x)
        k2 = f(x + hh * k1)
        k3 = f(x + hh * k2)
        k4 = f(x + h * k3)
        x = x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if k % every == 0:
            samples.append(x.copy())
    return np.array(samples), n_steps, 4 * n_steps


def scipy_run(f, x0, t_samples, method):
    def fun(t, y):
        return f(y)

    sol = solve_ivp(fun, (0.0, t_samples[-1]), x0, method=method, t_eval=t_samples, rtol=RTOL,
                    atol=ATOL)
    if not sol.success:
        raise RuntimeError(f"solve_ivp {method}: {sol.message}")
    # nfev includes the finite-difference Jacobian's evaluations for Radau and BDF.
    return sol.y.T, sol.nfev, sol.njev, sol.nlu


def block_of(name):
    """State block of a state name (flexair's layout): positions, attitude, velocities, rates,
    modal displacements, modal rates, actuators, engines, lag states."""
    for prefix, block in (("eta_dot.", "eta_dot"), ("eta.", "eta"), ("surface", "actuator"),
                          ("engine.", "engine"), ("lag", "lag"), ("quat_", "quat")):
        if name.startswith(prefix):
            return block
    return {"x_n": "pos", "y_n": "pos", "z_n": "pos", "u": "vel", "v": "vel", "w": "vel",
            "p": "rate", "q": "rate", "r": "rate"}.get(name, name)


class Agreement:
    """Max over the sample times and states of |a - b| / scale, with scale the largest
    magnitude of the state's block (all modal displacements, all lag states, ...) over both
    trajectories, so that a state which stays near zero is measured against its block and not
    against itself."""

    def __init__(self, names):
        self.names = names
        blocks = [block_of(n) for n in names]
        self.groups = {b: np.array([i for i, x in enumerate(blocks) if x == b]) for b in set(blocks)}

    def __call__(self, a, b):
        a, b = np.asarray(a), np.asarray(b)
        mag = np.maximum(np.abs(a).max(axis=0), np.abs(b).max(axis=0))
        scale = np.empty_like(mag)
        for idx in self.groups.values():
            scale[idx] = mag[idx].max()
        keep = scale > 0.0
        rel = np.abs(a - b)[:, keep] / scale[keep]
        t, i = np.unravel_index(rel.argmax(), rel.shape)
        return float(rel[t, i]), self.names[np.flatnonzero(keep)[i]]


def check_rhs(model, dump):
    worst = 0.0
    for xs, fs in (("x0", "f0"), ("x1", "f1")):
        x = np.array(dump[xs])
        fr = np.array(dump[fs])
        fp = model.rhs(x, np.array(dump["u0"]))
        floor = 1e-12 * np.abs(fr).max()
        rel = np.abs(fp - fr) / np.maximum(np.abs(fr), floor)
        i = int(rel.argmax())
        worst = max(worst, float(rel.max()))
        if rel.max() > 1e-10:
            raise SystemExit(
                f"NumPy RHS differs from flexair's at {xs}: state {dump['state_names'][i]} "
                f"{fp[i]!r} vs {fr[i]!r} (relative {rel[i]:.3e})"
            )
    return worst


def time_numpy_rhs(f, x):
    n = 200
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            f(x)
        dt = time.perf_counter() - t0
        if dt > 0.2:
            break
        n *= 4
    best = dt / n
    for _ in range(2):
        t0 = time.perf_counter()
        for _ in range(n):
            f(x)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


# Simulated durations (s) per size, chosen so that the slower side of each pair takes about
# 0.5-5 s on the 2-core benchmark machine: (fixed-step RK4, explicit adaptive, implicit adaptive).
DURATIONS = {5: (4.0, 30.0, 15.0), 20: (4.0, 20.0, 8.0), 100: (2.0, 8.0, 1.0)}


def run_size(exe, modes, reps, log):
    spec_text = run_rust(exe, "--modes", modes, "--dump-toml")
    spec = tomllib.loads(spec_text)
    dump = rust_json(exe, "--modes", modes, "--dump-rhs")
    model = Model(spec, dump["state_names"], dump["input_names"])
    n = model.n
    rhs_err = check_rhs(model, dump)
    x0 = np.array(dump["x0"])
    u0 = np.array(dump["u0"])

    u0_list = u0.tolist()

    def f(x):
        return model.rhs(x, u0_list)

    log(f"== {modes} modes, {n} states: NumPy RHS matches flexair's to {rhs_err:.1e} (relative)")
    rows = []

    # RHS cost.
    rust_rhs = rust_json(exe, "--modes", modes, "--rhs-only")["rhs_s"]
    np_rhs = time_numpy_rhs(f, x0)
    flops = model.rhs_flops()
    rhs_row = dict(states=n, modes=modes, flexair_rhs_s=rust_rhs, numpy_rhs_s=np_rhs, flops=flops)
    log(f"   RHS: flexair {rust_rhs * 1e6:.2f} us, NumPy {np_rhs * 1e6:.1f} us, {flops} flops")

    t_rk4, t_explicit, t_implicit = DURATIONS.get(modes, (0.5, 2.0, 1.0))
    agree = Agreement(dump["state_names"])

    # Reference: flexair dopri5 at rtol 1e-12 on the 0.1 s grid over the longest duration,
    # checked against SciPy DOP853 at the same tolerance.
    t_ref = max(t_rk4, t_explicit, t_implicit)
    ref = rust_json(exe, "--modes", modes, "--solver", "dopri5", "--dt", SAMPLE, "--duration",
                    t_ref, "--rtol", 1e-12, "--atol", 1e-14, "--sample", SAMPLE, "--reps", 1)
    ref_samples = np.array(ref["samples"])
    t_s = np.array(ref["sample_times"])
    sol = solve_ivp(lambda t, y: f(y), (0.0, t_s[-1]), x0, method="DOP853", t_eval=t_s,
                    rtol=1e-12, atol=1e-14)
    ref_check = agree(ref_samples, sol.y.T)
    log(f"   reference: flexair dopri5 and SciPy DOP853 at rtol 1e-12 agree to {ref_check[0]:.1e}"
        f" ({ref_check[1]}) over {t_ref:g} s")

    def vs_ref(samples):
        samples = np.asarray(samples)
        return agree(samples, ref_samples[: len(samples)])[0]

    def row(method, flexair, other, dur, r, wall, samples, nfev, njev=0, nlu=0):
        ag, worst = agree(r["samples"], samples)
        rows.append(dict(
            states=n, modes=modes, method=method, flexair=flexair, other=other, duration=dur,
            flexair_s=r["wall_s"], other_s=wall,
            flexair_steps=r["steps"], flexair_rejected=r["rejected_steps"],
            flexair_rhs=r["rhs_evals"], other_rhs=nfev,
            flexair_jac=r["jacobian_evals"], other_jac=njev,
            flexair_lu=r["lu_factorizations"], other_lu=nlu,
            agreement=ag, worst_state=worst,
            flexair_err=vs_ref(r["samples"]), other_err=vs_ref(samples),
        ))
        x = rows[-1]
        log(f"   {method} ({dur:g} s): flexair {flexair} {x['flexair_s'] * 1e3:.2f} ms "
            f"({x['flexair_steps']} steps, {x['flexair_rhs']} RHS, {x['flexair_jac']} J, "
            f"{x['flexair_lu']} LU), {other} {wall * 1e3:.1f} ms ({nfev} RHS, {njev} J, {nlu} LU);"
            f" speed-up {wall / x['flexair_s']:.1f}x; agreement {ag:.1e} ({worst}); vs reference "
            f"{x['flexair_err']:.1e} / {x['other_err']:.1e}")

    # flexair's runs at the small sizes take milliseconds: best of 50 spreads them over a
    # wall-clock window (0.2 to 1.5 s) like the Python side's best of `reps` (about 1.5 s), so
    # one burst of another tenant's load does not decide the flexair time.
    flex_reps = max(reps, 50) if modes < 100 else max(reps, 5)

    # Fixed-step RK4 at 1 ms.
    r = rust_json(exe, "--modes", modes, "--solver", "rk4", "--dt", RK4_DT, "--duration", t_rk4,
                  "--sample", SAMPLE, "--reps", flex_reps)
    n_steps = int(round(t_rk4 / RK4_DT))
    every = int(round(SAMPLE / RK4_DT))
    wall, (samples, _, nfev) = best_of(lambda: numpy_rk4(f, x0, RK4_DT, n_steps, every), reps)
    row("RK4, h = 1 ms", "rk4", "NumPy RK4 loop", t_rk4, r, wall, samples, nfev)

    # Adaptive: SciPy solve_ivp against flexair at the same tolerances (flexair's output
    # interval = the 0.1 s sample grid; SciPy samples it with t_eval). flexair has no
    # variable-order BDF, so SciPy's BDF is set against radau5a as well.
    flex = {}
    for solver, dur in (("dopri5", t_explicit), ("radau5a", t_implicit)):
        flex[solver] = rust_json(exe, "--modes", modes, "--solver", solver, "--dt", SAMPLE,
                                 "--duration", dur, "--rtol", RTOL, "--atol", ATOL,
                                 "--sample", SAMPLE, "--reps", flex_reps if modes < 100 else reps)
    # Diagnostic: radau5a with a single output interval (no landing on the 0.1 s grid).
    one = rust_json(exe, "--modes", modes, "--solver", "radau5a", "--dt", t_implicit,
                    "--duration", t_implicit, "--rtol", RTOL, "--atol", ATOL,
                    "--sample", t_implicit, "--reps", flex_reps if modes < 100 else reps)
    log(f"   radau5a with one output interval: {one['wall_s'] * 1e3:.2f} ms, {one['steps']} steps, "
        f"{one['lu_factorizations']} LU (0.1 s grid: {flex['radau5a']['wall_s'] * 1e3:.2f} ms, "
        f"{flex['radau5a']['lu_factorizations']} LU)")
    for method, solver, dur in (("RK45", "dopri5", t_explicit), ("Radau", "radau5a", t_implicit),
                                ("BDF", "radau5a", t_implicit)):
        r = flex[solver]
        t_s = np.array(r["sample_times"])
        wall, (samples, nfev, njev, nlu) = best_of(lambda: scipy_run(f, x0, t_s, method), reps)
        row(f"solve_ivp {method}", solver, f"SciPy {method}", dur, r, wall, samples, nfev, njev,
            nlu)
        if solver == "radau5a":
            rows[-1].update(flexair_one_interval_s=one["wall_s"],
                            flexair_one_interval_lu=one["lu_factorizations"])
    return rhs_row, rows


def ms(t):
    return f"{t * 1e3:.3g} ms" if t < 1.0 else f"{t:.3g} s"


def tables(rhs_rows, rows):
    out = [
        "| states | SciPy/NumPy method (simulated time) | flexair solver | flexair time "
        "| SciPy/NumPy time | speed-up | RHS evals flexair / SciPy | agreement "
        "| error vs reference flexair / SciPy |",
        "| ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        out.append(
            f"| {r['states']} | {r['other']} ({r['duration']:g} s) | {r['flexair']} | "
            f"{ms(r['flexair_s'])} | {ms(r['other_s'])} | {r['other_s'] / r['flexair_s']:.3g}x | "
            f"{r['flexair_rhs']} / {r['other_rhs']} | {r['agreement']:.1e} | "
            f"{r['flexair_err']:.1e} / {r['other_err']:.1e} |"
        )
    out += [
        "",
        "| states | flexair RHS | NumPy RHS | speed-up | flops per RHS | dense limit at 15 GFLOP/s "
        "| flexair / limit |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rhs_rows:
        lim = r["flops"] / 15e9
        out.append(
            f"| {r['states']} | {r['flexair_rhs_s'] * 1e6:.3g} us | {r['numpy_rhs_s'] * 1e6:.3g} us | "
            f"{r['numpy_rhs_s'] / r['flexair_rhs_s']:.3g}x | {r['flops']} | {lim * 1e6:.3g} us | "
            f"{r['flexair_rhs_s'] / lim:.3g} |"
        )
    # The targets.
    out.append("")
    for r in rows:
        if r["flexair"] == "rk4" and r["modes"] == 5:
            su = r["other_s"] / r["flexair_s"]
            out.append(f"- RK4 at {r['states']} states: {su:.0f}x the NumPy loop (target >= 100x): "
                       f"{'met' if su >= 100 else 'missed'}; NumPy "
                       f"{r['duration'] / RK4_DT / r['other_s']:.0f} steps/s, flexair "
                       f"{r['duration'] / RK4_DT / r['flexair_s']:.0f} steps/s.")
    for r in rows:
        if r["other"] == "SciPy Radau":
            su = r["other_s"] / r["flexair_s"]
            out.append(f"- radau5a at {r['states']} states: {su:.2g}x SciPy Radau (target >= 10x): "
                       f"{'met' if su >= 10 else 'missed'}.")
    for r in rhs_rows:
        if r["modes"] == 100:
            q = r["flexair_rhs_s"] / (r["flops"] / 15e9)
            qi = r["flexair_rhs_s"] / (155e3 / 15e9)
            out.append(f"- RHS at {r['states']} states: {r['flexair_rhs_s'] * 1e6:.1f} us = {q:.2f}x the "
                       f"dense limit of this count ({r['flops']} flops, {r['flops'] / 15e9 * 1e6:.1f} us), "
                       f"{qi:.2f}x the issue's (155000 flops, 10.3 us) (target <= 1.5x): "
                       f"{'met' if max(q, qi) <= 1.5 else 'met against the issue count only' if qi <= 1.5 else 'missed'}.")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--modes", default="5,20,100", help="comma-separated mode counts")
    ap.add_argument("--exe", help="the compare example (default $CARGO_TARGET_DIR or target/"
                    "release/examples/compare)")
    ap.add_argument("--reps", type=int, default=3, help="repetitions per timing (best kept)")
    ap.add_argument("--json", help="also write the raw results here")
    args = ap.parse_args()
    exe = exe_path(args.exe)
    if not exe.exists():
        sys.exit(f"{exe} not found; build it: cargo build --release -p flexair-core --example compare")

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    log(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, NumPy {np.__version__}, "
        f"SciPy {__import__('scipy').__version__}, {exe}")
    rhs_rows, rows = [], []
    for modes in [int(m) for m in args.modes.split(",")]:
        a, b = run_size(exe, modes, args.reps, log)
        rhs_rows.append(a)
        rows.extend(b)
    print(tables(rhs_rows, rows))
    if args.json:
        Path(args.json).write_text(json.dumps(dict(rhs=rhs_rows, runs=rows), indent=1))


if __name__ == "__main__":
    main()

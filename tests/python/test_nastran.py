"""flexair.nastran.from_nastran (issue 15 item 5, Python route): the file it writes equals the
one `flexair import nastran` writes for the same data, byte for byte (an F06 listing; an OP4
file of QHH, one matrix per k written here, or one matrix of column blocks written by
pyNastran's OUTPUT4 writer). The OP2 route is tested on pyNastran's own eigenvalue result object
(`RealEigenvalues`, filled with the F06's numbers) and an eigenvector object with the layout of
pyNastran's `RealEigenvectorArray` (`data` (modes, nodes, 6), `node_gridtype`, `modes`):
pyNastran 1.4.1 cannot write an OP2 file of eigenvectors, so no OP2 file is read here. The
grid positions of the BDF route come from a BDF written by pyNastran (GRID and AERO cards)."""
import subprocess
import types

import numpy as np
import pytest

import flexair
from flexair import nastran

pynastran = pytest.importorskip("pyNastran")

F06 = """1    WING                                                      DECEMBER  18, 2026  MSC Nastran   PAGE     3
0                                                                                                SUBCASE 1
                                              R E A L   E I G E N V A L U E S
   MODE    EXTRACTION      EIGENVALUE            RADIANS             CYCLES            GENERALIZED         GENERALIZED
    NO.       ORDER                                                                       MASS              STIFFNESS
        1         1        -2.345678E-06        1.531561E-03        2.437548E-04        1.000000E+00       -2.345678E-06
        2         2         3.947842E+03        6.283185E+01        1.000000E+01        1.000000E+00        3.947842E+03
        3         3         1.579137E+04        1.256637E+02        2.000000E+01        2.500000E+00        3.947842E+04
1    WING                                                                                                         PAGE     4
      EIGENVALUE = -2.345678E-06
          CYCLES =  2.437548E-04         R E A L   E I G E N V E C T O R   N O .          1
      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3
             1001      G      0.0            0.0            1.000000E+00   0.0            0.0            0.0
             1002      G      0.0            0.0            1.000000E+00   0.0            0.0            0.0
      EIGENVALUE =  3.947842E+03
          CYCLES =  1.000000E+01         R E A L   E I G E N V E C T O R   N O .          2
      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3
             1001      G      0.0            0.0            1.000000E+00   0.0           -2.500000E-02   0.0
1    WING                                                                                                         PAGE     5
      EIGENVALUE =  3.947842E+03
          CYCLES =  1.000000E+01         R E A L   E I G E N V E C T O R   N O .          2
      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3
             1002      G      1.234567E-03  -4.000000E-04   8.000000E-01   1.000000E-02  -3.000000E-02   0.0
      EIGENVALUE =  1.579137E+04
          CYCLES =  2.000000E+01         R E A L   E I G E N V E C T O R   N O .          3
      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3
             1001      G      0.0            0.0           -1.000000E+00   0.0            5.000000E-02   0.0
             1002      G      0.0            0.0            2.000000E-01   0.0            7.000000E-02   0.0
"""

KS = [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0]


def q(n, k, mach):
    i = np.arange(n)[:, None]
    j = np.arange(n)[None, :]
    re = (1.0 + mach) * (0.3 * i - 0.7 * j + 0.1) - k * k * (0.2 + 0.05 * (i + j))
    im = k * (0.5 - 0.25 * i + 0.125 * j) + 0.0 * j
    return re + 1j * im


def op4_text(mats):
    """ASCII OP4, dense complex double (1P,3E23.16), one column record per column."""
    out = []
    for name, a in mats:
        rows, cols = a.shape
        out.append(f"{cols:8}{rows:8}{2:8}{4:8}{name:<8}1P,3E23.16")
        for j in range(cols):
            vals = [x for i in range(rows) for x in (a[i, j].real, a[i, j].imag)]
            out.append(f"{j + 1:8}{1:8}{len(vals):8}")
            for c in range(0, len(vals), 3):
                out.append("".join(f"{v:23.16E}" for v in vals[c:c + 3]))
        out.append(f"{cols + 1:8}{1:8}{1:8}")
        out.append(f"{1.0:23.16E}")
    return "\n".join(out) + "\n"


def cli(flexair_bin, cwd, *args):
    r = subprocess.run([flexair_bin, *args], cwd=cwd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


MK = "0.3:" + ",".join(str(k) for k in KS)
XYZ = {1001: (1.5, -2.0, 0.25), 1002: (3.0, 4.0, 0.0)}
XYZ_ARGS = ["--grid-xyz", "1001=1.5,-2.0,0.25", "--grid-xyz", "1002=3.0,4.0,0.0"]


def test_f06_route_writes_the_clis_file_byte_for_byte(flexair_bin, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wing.f06").write_text(F06)
    # One 2 x 2 QHH per k (elastic modes only): referenced.
    mats = [("QHH", q(3, k, 0.3)[1:, 1:]) for k in KS]
    (tmp_path / "qhh.op4").write_text(op4_text(mats))
    cli(flexair_bin, tmp_path, "import", "nastran", "--f06", "wing.f06", "--op4", "qhh.op4",
        "--mkaero", MK, "--refc", "1.8", *XYZ_ARGS, "--out", "cli.toml")
    s = nastran.from_nastran("py.toml", f06="wing.f06", op4="qhh.op4",
                             mkaero=[(0.3, KS)], refc=1.8, grid_xyz=XYZ)
    assert s["gaf"] == "referenced" and s["modes"] == 2 and s["rigid_dropped"] == 1
    assert s["points"] == 2
    assert (tmp_path / "py.toml").read_bytes() == (tmp_path / "cli.toml").read_bytes()
    # The file loads and holds the F06's numbers (the basic frame x aft, z up in body axes).
    ac = flexair.Aircraft.from_file("py.toml")
    assert ac.state_names.count("eta.mode_2") == 1 and "eta.mode_3" in ac.state_names
    text = (tmp_path / "py.toml").read_text()
    assert "frequency_hz = " + repr(np.sqrt(3.947842e03) / (2 * np.pi)) in text
    assert 'shapes.grid_1002 = { translation = [-0.001234567, -0.0004, -0.8], rotation = [-0.01, -0.03, 0.0] }' in text
    assert "reference_semichord_m = 0.9" in text
    assert "k = omega b / V with b = c / 2" in text


def test_pynastran_column_blocks_and_several_options(flexair_bin, tmp_path, monkeypatch):
    from pyNastran.op2.result_objects.matrix import Matrix
    from pyNastran.op4.op4 import OP4

    monkeypatch.chdir(tmp_path)
    (tmp_path / "wing.f06").write_text(F06)
    # The AMP layout: one 3 x (3 n_k) matrix over every mode, written by pyNastran.
    m = Matrix("QHH", 2)
    m.data = np.hstack([q(3, k, 0.3) for k in KS])
    OP4().write_op4(str(tmp_path / "qhh.op4"), {"QHH": m}, precision="double", is_binary=False)
    args = ["--op4", "qhh.op4", "--mkaero", MK, "--refc", "1.8", "--grids", "1002",
            "--damping", "0.02", "--symmetry", "antisymmetric", "--basic-frame", "body",
            "--name", "w"]
    cli(flexair_bin, tmp_path, "import", "nastran", "--f06", "wing.f06", *args, *XYZ_ARGS,
        "--out", "cli.toml")
    s = nastran.from_nastran("py.toml", f06="wing.f06", op4="qhh.op4", mkaero=[(0.3, KS)],
                             refc=1.8, grids=[1002], damping=0.02, symmetry="antisymmetric",
                             basic_frame="body", name="w", grid_xyz=XYZ)
    # Referenced: each k's columns and the elastic rows cut by ranges.
    assert s["gaf"] == "referenced" and s["inline_reason"] is None
    assert (tmp_path / "py.toml").read_bytes() == (tmp_path / "cli.toml").read_bytes()
    text = (tmp_path / "py.toml").read_text()
    assert 'part = "real", rows = [1, 3], columns = [22, 24] }' in text
    # Elsewhere than the output's folder: inline, the same on both routes.
    (tmp_path / "sub").mkdir()
    cli(flexair_bin, tmp_path, "import", "nastran", "--f06", "wing.f06", *args, *XYZ_ARGS,
        "--out", "sub/cli.toml")
    s = nastran.from_nastran("sub/py.toml", f06="wing.f06", op4="qhh.op4", mkaero=[(0.3, KS)],
                             refc=1.8, grids=[1002], damping=0.02, symmetry="antisymmetric",
                             basic_frame="body", name="w", grid_xyz=XYZ)
    assert s["gaf"] == "inline" and "not inside the output file's folder" in s["inline_reason"]
    assert (tmp_path / "sub/py.toml").read_bytes() == (tmp_path / "sub/cli.toml").read_bytes()
    a = flexair.Aircraft.from_file("py.toml")
    b = flexair.Aircraft.from_file("sub/py.toml")
    ra = a.flutter(altitude=0.0, speeds=[50.0, 60.0], method="pk").to_dict()
    rb = b.flutter(altitude=0.0, speeds=[50.0, 60.0], method="pk").to_dict()
    assert _numbers(ra) == _numbers(rb) and len(_numbers(ra)) > 10


def _numbers(v):
    """Every number of a nested result, in order (strings, which may name files, left out)."""
    if isinstance(v, dict):
        return [x for k in sorted(v) for x in _numbers(v[k])]
    if isinstance(v, (list, tuple)):
        return [x for e in v for x in _numbers(e)]
    if isinstance(v, bool) or v is None:
        return [v]
    if isinstance(v, (int, float)):
        return [v]
    if isinstance(v, np.ndarray):
        return v.ravel().tolist()
    return []
    got = flexair.read_op4(tmp_path / "qhh.op4")["QHH"]
    np.testing.assert_array_equal(got, m.data)


def _uncommented(text):
    """The file without comments and without the lines that name the source files."""
    keep = []
    for line in text.splitlines():
        line = line.split("   #")[0].rstrip()
        if line.startswith("#") or line.startswith("provenance") or line.startswith("name = \"w"):
            continue
        keep.append(line)
    return keep


def _op2_like():
    """The F06's modes as pyNastran result objects (see the module docstring)."""
    from pyNastran.op2.tables.lama_eigenvalues.lama_objects import RealEigenvalues

    lama = RealEigenvalues("", "LAMA", 3)
    rows = [(1, 1, -2.345678e-06, 1.531561e-03, 2.437548e-04, 1.0, -2.345678e-06),
            (2, 2, 3.947842e03, 6.283185e01, 1.0e01, 1.0, 3.947842e03),
            (3, 3, 1.579137e04, 1.256637e02, 2.0e01, 2.5, 3.947842e04)]
    lama.eigenvalues = np.array([r[2] for r in rows])   # float64: the F06's digits
    lama.radians = np.array([r[3] for r in rows])
    lama.cycles = np.array([r[4] for r in rows])
    lama.generalized_mass = np.array([r[5] for r in rows])
    lama.generalized_stiffness = np.array([r[6] for r in rows])
    lama.mode[:] = [1, 2, 3]
    lama.extraction_order[:] = [1, 2, 3]
    data = np.array([
        [[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, 0, 0], [9, 9, 9, 9, 9, 9]],
        [[0, 0, 1, 0, -2.5e-2, 0], [1.234567e-3, -4e-4, 0.8, 1e-2, -3e-2, 0], [9, 9, 9, 9, 9, 9]],
        [[0, 0, -1, 0, 5e-2, 0], [0, 0, 0.2, 0, 7e-2, 0], [9, 9, 9, 9, 9, 9]],
    ], dtype=float)
    # Grid 5000 is a scalar point (type 2): skipped as the F06 parser skips `S` rows.
    ev = types.SimpleNamespace(modes=np.array([1, 2, 3]), data=data,
                               node_gridtype=np.array([[1001, 1], [1002, 1], [5000, 2]]))
    return types.SimpleNamespace(eigenvalues={"": lama}, eigenvectors={1: ev})


def test_op2_route_gives_the_f06_routes_model(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wing.f06").write_text(F06)
    mats = [("QHH", q(3, k, 0.3)) for k in KS]   # every mode: the rigid rows are dropped
    (tmp_path / "qhh.op4").write_text(op4_text(mats))
    common = dict(op4="qhh.op4", mkaero=[(0.3, KS)], refc=1.8, grid_xyz=XYZ, name="w")
    nastran.from_nastran("f06.toml", f06="wing.f06", **common)
    s = nastran.from_nastran("op2.toml", op2=_op2_like(), **common)
    assert s["rigid_dropped"] == 1 and s["gaf"] == "referenced"   # rows = [1, 3] ...
    a = _uncommented((tmp_path / "f06.toml").read_text())
    b = _uncommented((tmp_path / "op2.toml").read_text())
    assert a == b
    rows, vectors = nastran.modes_from_op2(_op2_like())
    assert [g for g, _ in vectors[0][1]] == [1001, 1002]


def test_bdf_grid_positions_and_refc(tmp_path, monkeypatch):
    from pyNastran.bdf.bdf import BDF

    monkeypatch.chdir(tmp_path)
    (tmp_path / "wing.f06").write_text(F06)
    mats = [("QHH", q(3, k, 0.3)[1:, 1:]) for k in KS]
    (tmp_path / "qhh.op4").write_text(op4_text(mats))
    model = BDF(debug=None)
    for gid, p in XYZ.items():
        model.add_grid(gid, list(p))
    model.add_aero(velocity=100.0, cref=1.8, rho_ref=1.225)
    model.add_mkaero1([0.3], KS)
    model.write_bdf(str(tmp_path / "wing.bdf"))
    nastran.from_nastran("xyz.toml", f06="wing.f06", op4="qhh.op4", mkaero=[(0.3, KS)],
                         refc=1.8, grid_xyz=XYZ)
    # REFC and the single MKAERO1 card from the BDF.
    nastran.from_nastran("bdf.toml", f06="wing.f06", op4="qhh.op4", bdf="wing.bdf")
    a = _uncommented((tmp_path / "xyz.toml").read_text())
    b = _uncommented((tmp_path / "bdf.toml").read_text())
    assert a == b
    assert "the GRID cards of wing.bdf" in (tmp_path / "bdf.toml").read_text()


def test_bad_input_is_located(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wing.f06").write_text(F06)
    with pytest.raises(flexair.ConfigError, match="wing.f06:16:1: eigenvector 2 has no grid 1003"):
        nastran.from_nastran("a.toml", f06="wing.f06", grids=[1003], grid_xyz={1003: (0, 0, 0)})
    (tmp_path / "none.f06").write_text("1  NOTHING\n")
    with pytest.raises(flexair.ConfigError, match="none.f06.*R E A L   E I G E N V A L U E S"):
        nastran.from_nastran("a.toml", f06="none.f06")
    (tmp_path / "q.op4").write_text(op4_text([("QXX", q(2, 0.1, 0.3))]))
    with pytest.raises(flexair.ConfigError, match="q.op4: holds no matrix named QHH"):
        nastran.from_nastran("a.toml", f06="wing.f06", op4="q.op4", mkaero=[(0.3, [0.1])],
                             refc=1.0)
    with pytest.raises(flexair.InputError, match="exactly one of f06= and op2="):
        nastran.from_nastran("a.toml")
    with pytest.raises(flexair.InputError, match="basic_frame"):
        nastran.from_nastran("a.toml", f06="wing.f06", basic_frame="nose")
    assert not (tmp_path / "a.toml").exists()

"""External matrix files from Python (issue 15, item 3): matrices of the aircraft file given as
`{ file = ... }` references to .npy files written here by numpy (and one OP4 file written by
pyNastran's OUTPUT4 writer), `Aircraft.from_file(..., allow_external_files=True)` for files
outside the aircraft file's folder, and `Aircraft.external_files`."""
import re

import numpy as np
import pytest

import flexair

FIXTURE = "tests/fixtures/typical_section_clamped.toml"


def matrices(text):
    """The a0, a1, a2 of the fixture's model, as numpy arrays (parsed from its text)."""
    out = {}
    for key in ("a0", "a1", "a2"):
        m = re.search(rf"^{key} = (\[\[.*\]\])$", text, re.M)
        out[key] = np.array(eval(m.group(1)), dtype=float)
    return out


def replace(text, key, ref):
    return re.sub(rf"^{key} = \[\[.*\]\]$", f"{key} = {ref}", text, flags=re.M)


def params(ac):
    return [(p["path"], p["value"]) for p in ac.params()]


@pytest.fixture()
def case(root, tmp_path):
    text = (root / FIXTURE).read_text()
    inline = flexair.Aircraft.from_file(root / FIXTURE)
    folder = tmp_path / "ac"
    folder.mkdir()
    return text, matrices(text), inline, folder


def test_numpy_files_give_the_inline_aircraft(case):
    text, m, inline, folder = case
    np.save(folder / "phi.npy", m["a0"])                           # C order, float64
    np.save(folder / "a1.npy", np.asfortranarray(m["a1"]))         # Fortran order
    np.save(folder / "q.npy", m["a0"] + 1j * m["a2"])              # complex128
    t = replace(text, "a0", '{ file = "phi.npy" }')
    t = replace(t, "a1", '{ file = "a1.npy" }')
    t = replace(t, "a2", '{ file = "q.npy", part = "imag" }')
    (folder / "ac.toml").write_text(t)
    ac = flexair.Aircraft.from_file(folder / "ac.toml")
    assert params(ac) == params(inline)
    files = {f["file"]: f for f in ac.external_files}
    assert sorted(files) == ["a1.npy", "phi.npy", "q.npy"]
    assert files["phi.npy"]["fields"] == ["gaf.unsteady.models[0].a0"]
    assert files["q.npy"]["size_bytes"] == (folder / "q.npy").stat().st_size
    assert all(f["attached"] and len(f["sha256"]) == 64 for f in files.values())
    assert inline.external_files == []
    # The files are not needed once loaded.
    for f in folder.glob("*.npy"):
        f.unlink()
    assert params(ac.with_params({})) == params(inline)


def test_complex_data_need_a_part(case):
    text, m, _, folder = case
    np.save(folder / "q.npy", m["a0"] + 1j * m["a2"])
    (folder / "ac.toml").write_text(replace(text, "a0", '{ file = "q.npy" }'))
    with pytest.raises(flexair.ConfigError) as e:
        flexair.Aircraft.from_file(folder / "ac.toml")
    d = e.value.diagnostics[0]
    assert d["path"] == "gaf.unsteady.models[0].a0" and d["line"] > 0
    assert "q.npy" in d["message"] and "complex data" in d["message"]


def test_files_outside_the_folder_need_the_argument(case):
    text, m, inline, folder = case
    np.save(folder.parent / "a0.npy", m["a0"])
    (folder / "ac.toml").write_text(replace(text, "a0", '{ file = "../a0.npy" }'))
    with pytest.raises(flexair.ConfigError) as e:
        flexair.Aircraft.from_file(folder / "ac.toml")
    msg = e.value.diagnostics[0]["message"]
    assert "../a0.npy" in msg and "allow_external_files=True" in msg
    ac = flexair.Aircraft.from_file(folder / "ac.toml", allow_external_files=True)
    assert params(ac) == params(inline)


def test_pynastran_op4_file(case):
    pytest.importorskip("pyNastran")
    from pyNastran.op2.result_objects.matrix import Matrix
    from pyNastran.op4.op4 import OP4

    text, m, inline, folder = case
    out = {}
    for name, a in {"A0": m["a0"], "QC": m["a1"] + 1j * m["a2"]}.items():
        mat = Matrix(name, 2)
        mat.data = a
        out[name] = mat
    OP4().write_op4(folder / "gaf.op4", out, precision="double", is_binary=False)
    t = replace(text, "a0", '{ file = "gaf.op4", name = "A0" }')
    t = replace(t, "a1", '{ file = "gaf.op4", name = "QC", part = "real" }')
    t = replace(t, "a2", '{ file = "gaf.op4", name = "QC", part = "imag" }')
    (folder / "ac.toml").write_text(t)
    ac = flexair.Aircraft.from_file(folder / "ac.toml")
    assert params(ac) == params(inline)
    (f,) = ac.external_files
    assert f["file"] == "gaf.op4" and len(f["fields"]) == 3
    (folder / "bad.toml").write_text(replace(text, "a0", '{ file = "gaf.op4", name = "QHH" }'))
    with pytest.raises(flexair.ConfigError) as e:
        flexair.Aircraft.from_file(folder / "bad.toml")
    msg = e.value.diagnostics[0]["message"]
    assert "gaf.op4" in msg and "no matrix named `QHH`" in msg

"""The files sped writes, read by pandas and numpy as they are and by
sped_io. The `sped` binary comes from $SPED_BIN (CI sets it to the one
`cargo test` built), else target/{debug,release}/sped."""

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.dirname(HERE))

import sped_io  # noqa: E402

# A small 2D sand column on a rigid floor: 20 × 10 particles, a few
# snapshots, CSV and VTU, with a fracturing material so the counts
# (active_flaws, flaws) are there too.
SCENE = """
dimension = 2

[run]
end_time = 2.0e-3

[sph]
viscosity = { alpha = 0.5, beta = 1.0 }

[gravity]
model = "uniform"
acceleration = [0.0, -9.81, 0.0]

[[materials]]
name = "rock"
eos = { model = "linear", density = 2600.0, bulk_modulus = 2.0e7 }
shear_modulus = 1.2e7
strength = { model = "friction", coefficient = 0.382 }
fracture = { model = "benz_asphaug", weibull_k = 4e35, weibull_m = 9.0, seed = 3 }

[[bodies]]
material = "rock"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.0] } }
spacing = 0.01

[[bodies]]
material = "rock"
shape = { box = { min = [-0.05, -0.03, 0.0], max = [0.25, 0.0, 0.0] } }
spacing = 0.01
boundary = true

[output]
dir = "out"
every = 1.0e-3
formats = ["csv", "vtu"]
"""


def sped_binary():
    env = os.environ.get("SPED_BIN")
    if env:
        return env
    for profile in ("debug", "release"):
        path = os.path.join(ROOT, "target", profile, "sped")
        if os.path.exists(path):
            return path
    pytest.skip("no sped binary: build it (cargo build -p sped-cli) or set SPED_BIN")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    base = tmp_path_factory.mktemp("sped")
    scene = base / "scene.toml"
    scene.write_text(SCENE)
    out = base / "out"
    r = subprocess.run([sped_binary(), "-q", "run", str(scene), "--output", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out, json.loads(r.stdout.strip().splitlines()[-1])


def frames(out, ext):
    return sorted(p for p in out.iterdir() if p.name.startswith("snapshot_") and p.suffix == ext)


def test_pandas_and_numpy_read_the_csv_as_it_is(run):
    out, _ = run
    csv = frames(out, ".csv")
    assert len(csv) >= 2
    df = pd.read_csv(csv[-1])
    assert list(df.columns[:3]) == ["x", "y", "z"]
    # Counts, ids and kinds are integers, the fields floats.
    for name in ("material", "kind", "id", "active_flaws", "flaws"):
        assert df[name].dtype == np.int64, name
    for name in ("density", "vx", "s_xx", "damage"):
        assert df[name].dtype == np.float64, name
    assert sorted(df["id"]) == list(range(len(df)))
    assert set(df["kind"]) == {0, 1}
    arr = np.genfromtxt(csv[-1], delimiter=",", names=True)
    assert arr.shape == (len(df),)
    np.testing.assert_array_equal(arr["density"], df["density"].to_numpy())


def test_the_sidecar_gives_time_and_units(run):
    out, _ = run
    csv = frames(out, ".csv")
    meta = json.loads(open(sped_io.metadata_path(csv[-1])).read())
    assert meta["format"] == "sped-snapshot-csv" and meta["time_s"] > 0
    columns = {c["name"]: c for c in meta["columns"]}
    assert list(columns) == list(pd.read_csv(csv[-1]).columns)
    assert columns["density"]["unit"] == "kg/m^3" and columns["s_xx"]["unit"] == "Pa"
    assert columns["id"]["type"] == "integer" and columns["x"]["type"] == "float"


def test_the_reader_gives_the_same_frame_from_csv_and_vtu(run):
    out, _ = run
    a = sped_io.read_snapshot(frames(out, ".csv")[-1])
    b = sped_io.read_snapshot(frames(out, ".vtu")[-1])
    assert a.attrs["time_s"] == pytest.approx(b.attrs["time_s"], rel=0, abs=0)
    assert a.attrs["units"]["vx"] == "m/s"
    # The VTU holds every column of the CSV (tensor components reordered
    # back from ParaView's), with the same values.
    assert set(a.columns) == set(b.columns)
    for name in a.columns:
        np.testing.assert_array_equal(a[name].to_numpy(), b[name].to_numpy(), err_msg=name)


def test_the_series_is_every_frame(run):
    out, _ = run
    series = sped_io.read_series(out / "snapshot.pvd")
    n = len(sped_io.read_snapshot(frames(out, ".vtu")[0]))
    times = sorted(set(series["time_s"]))
    assert len(times) == len(frames(out, ".vtu")) and times[0] == 0.0
    assert len(series) == n * len(times) and series.columns[0] == "time_s"
    listed = sped_io.read_series(out / "snapshot.pvd", frames=True)
    assert [t for t, _ in listed] == times


def test_a_snapshot_of_an_earlier_sped_still_reads(tmp_path):
    old = tmp_path / "old.csv"
    old.write_text("# time = 2.5e0\nx,y,z,density\n1e0,0e0,0e0,3e0\n")
    df = sped_io.read_snapshot(old)
    assert df.attrs["time_s"] == 2.5 and df["density"].tolist() == [3.0]


def test_the_json_line_names_its_keys(run):
    _, line = run
    for key in ("case", "steps", "wall_s"):
        assert key in line, key


def test_the_hdf5_series_reads_as_its_csv(tmp_path):
    """An HDF5 series (`.xmf` index, one `.h5` per frame) read by sped_io
    gives the CSV snapshots' frames, column for column. Needs h5py and a
    `sped` built with `--features hdf5`; CI sets SPED_REQUIRE_HDF5=1 where
    it has both, and then a missing one fails instead of skipping."""
    required = os.environ.get("SPED_REQUIRE_HDF5") == "1"
    try:
        import h5py  # noqa: F401
    except ImportError:
        if required:
            raise
        pytest.skip("no h5py")
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.replace('formats = ["csv", "vtu"]', 'formats = ["csv", "hdf5"]'))
    out = tmp_path / "out"
    r = subprocess.run([sped_binary(), "-q", "run", str(scene), "--output", str(out)], capture_output=True, text=True)
    if r.returncode == 2 and "hdf5" in r.stderr and not required:
        pytest.skip("this sped has no HDF5 support: " + r.stderr.strip())
    assert r.returncode == 0, r.stderr
    series = sped_io.read_series(out / "snapshot.xmf", frames=True)
    csv = frames(out, ".csv")
    assert len(series) == len(csv) >= 2
    for (t, h5), path in zip(series, csv):
        c = sped_io.read_snapshot(path)
        assert t == c.attrs["time_s"]
        assert set(h5.columns) == set(c.columns), set(h5.columns) ^ set(c.columns)
        for name in c.columns:
            np.testing.assert_array_equal(h5[name].to_numpy(), c[name].to_numpy(), err_msg=name)
            assert h5[name].dtype == c[name].dtype, name

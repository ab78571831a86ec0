"""Zarr artifacts: chunking, round trip, and 2-D slices that need only the chunks they cut."""

from pathlib import Path

import numpy as np
import pytest

from storage import artifacts


def axes_for(shape):
    return [{"name": f"q{k}", "unit": "rad", "lower": -1.0, "upper": 1.0, "divisions": n,
             "periodic": False} for k, n in enumerate(shape)]


def test_chunks_are_about_a_mebibyte_and_roughly_cubic():
    chunks = artifacts.chunk_shape((300, 300, 300), 4)
    assert max(chunks) - min(chunks) <= 1
    assert 0.5 < np.prod(chunks) * 4 / 2**20 <= 1.0
    assert artifacts.chunk_shape((10, 3000, 3000), 4)[0] == 10  # a short axis is kept whole
    assert artifacts.chunk_shape((50, 60, 2), 4, grid_ndim=2) == (50, 60, 2)


def test_round_trip_keeps_values_and_metadata(tmp_path):
    array = np.random.default_rng(0).random((20, 30, 2)).astype(np.float32)
    axes = axes_for((20, 30)) + [{"name": "action", "divisions": 2}]
    entry = artifacts.write_array(tmp_path, "job/policy.zarr", array, axes, {"spec_hash": "abc"})
    assert entry["shape"] == [20, 30, 2] and entry["nbytes"] == array.nbytes
    np.testing.assert_array_equal(artifacts.read_array(tmp_path, "job/policy.zarr"), array)
    attrs = artifacts.open_array(tmp_path, "job/policy.zarr").attrs.asdict()
    assert attrs["spec_hash"] == "abc" and attrs["axes"][0]["name"] == "q0"
    cut = artifacts.read_slice(tmp_path, "job/policy.zarr", axes, 0, 1, {}, component=1)
    np.testing.assert_array_equal(cut.values, array[:, :, 1])


def chunk_files(root: Path) -> list[Path]:
    return [p for p in root.rglob("*") if p.is_file() and "c" in p.relative_to(root).parts]


def test_slice_reads_only_the_chunks_it_cuts(tmp_path):
    shape = (24, 24, 24, 8)
    array = np.arange(np.prod(shape), dtype=np.float32).reshape(shape)
    axes = axes_for(shape)
    artifacts.write_array(tmp_path, "a.zarr", array, axes, chunk_bytes=4096)  # many small chunks
    z = artifacts.open_array(tmp_path, "a.zarr")
    chunks = z.chunks
    at = {1: 0.1, 3: -1.0}
    i1 = int(round((0.1 + 1) / (2 / 23)))
    keep = {(c0, i1 // chunks[1], c2, 0) for c0 in range(-(-24 // chunks[0]))
            for c2 in range(-(-24 // chunks[2]))}
    files = chunk_files(tmp_path / "a.zarr")
    assert len(files) > len(keep) * 4
    for f in files:  # delete every chunk the slice should not need
        key = tuple(int(p) for p in f.relative_to(tmp_path / "a.zarr").parts[1:])
        if key not in keep:
            f.unlink()
    cut = artifacts.read_slice(tmp_path, "a.zarr", axes, 2, 0, at)
    np.testing.assert_array_equal(cut.values, array[:, i1, :, 0].T)
    assert cut.at == {1: (i1, pytest.approx(-1 + i1 * 2 / 23)), 3: (0, -1.0)}
    np.testing.assert_allclose(cut.coords[0], np.linspace(-1, 1, 24))


def test_slice_rejects_bad_axes(tmp_path):
    artifacts.write_array(tmp_path, "b.zarr", np.zeros((4, 5), np.float32), axes_for((4, 5)))
    with pytest.raises(ValueError):
        artifacts.read_slice(tmp_path, "b.zarr", axes_for((4, 5)), 0, 0, {})


def test_a_slice_far_out_on_a_periodic_axis_wraps_and_on_a_bounded_axis_clamps(tmp_path):
    """Coordinates near the float limit used to overflow the index (a 500 at the API)."""
    array = np.arange(4 * 5 * 6, dtype=np.float32).reshape(4, 5, 6)
    axes = axes_for((4, 5, 6))
    axes[2].update(lower=0.0, upper=0.6, periodic=True)   # points 0, 0.1, …, 0.5; 0.6 ≡ 0
    artifacts.write_array(tmp_path, "c.zarr", array, axes)
    for x, k in ((1e308, None), (-1e308, None), (1.32, 1), (-0.09, 5)):
        cut = artifacts.read_slice(tmp_path, "c.zarr", axes, 0, 1, {2: x})
        n = cut.at[2][0]
        assert 0 <= n < 6 and (k is None or n == k)
        np.testing.assert_array_equal(cut.values, array[:, :, n])
    assert artifacts.read_slice(tmp_path, "c.zarr", axes, 0, 2, {1: 1e308}).at[1][0] == 4
    assert artifacts.read_slice(tmp_path, "c.zarr", axes, 0, 2, {1: -1e308}).at[1][0] == 0


def test_a_missing_chunk_file_is_reported_not_read_as_zeros(tmp_path):
    # zarr leaves a chunk of fill values unwritten, so a lost chunk file used to read as zeros
    array = np.zeros((40, 40), np.float32)
    array[:20] = 1.0
    axes = axes_for(array.shape)
    artifacts.write_array(tmp_path, "v.zarr", array, axes, chunk_bytes=1600)   # 20 × 20 chunks
    files = chunk_files(tmp_path / "v.zarr")
    assert len(files) == 4                                  # the all-zero chunks are written too
    (tmp_path / "v.zarr" / "c" / "1" / "1").unlink()        # a chunk of zeros
    with pytest.raises(artifacts.ArtifactMissing, match="1 of the 4 chunk files"):
        artifacts.read_array(tmp_path, "v.zarr")
    with pytest.raises(artifacts.ArtifactMissing, match="1 of the 4 chunk files"):
        artifacts.read_slice(tmp_path, "v.zarr", axes, 0, 1, {})


def test_a_damaged_chunk_or_metadata_file_is_reported_as_damage(tmp_path):
    # found by probing (2026-12-20): garbage in a chunk gave a 500, in zarr.json a 422
    axes = axes_for((40, 40))
    for name in ("chunk.zarr", "meta.zarr"):
        artifacts.write_array(tmp_path, name, np.ones((40, 40), np.float32), axes,
                              chunk_bytes=1600)
    (tmp_path / "chunk.zarr" / "c" / "0" / "0").write_bytes(b"not a blosc frame")
    (tmp_path / "meta.zarr" / "zarr.json").write_text("{not json")
    for name in ("chunk.zarr", "meta.zarr"):
        with pytest.raises(artifacts.ArtifactMissing, match="is damaged"):
            artifacts.read_array(tmp_path, name)
        with pytest.raises(artifacts.ArtifactMissing, match="is damaged"):
            artifacts.read_slice(tmp_path, name, axes, 0, 1, {})


def test_an_empty_array_reads_back_empty(tmp_path):
    """Found by probing (2026-12-20): a pi2 test walk that fell before its first strike
    stored `test_impacts` of shape (0, 29) with chunks of 0, and every read of it was a 500
    (integer division by zero while listing its chunk files)."""
    axes = [{"name": "impact", "unit": "", "divisions": 0},
            {"name": "column", "unit": "", "divisions": 29}]
    artifacts.write_array(tmp_path, "job/test_impacts", np.empty((0, 29)), axes)
    assert artifacts.open_array(tmp_path, "job/test_impacts").chunks == (1, 29)
    assert artifacts.read_array(tmp_path, "job/test_impacts").shape == (0, 29)

    import zarr                                  # one written before, with chunks of 0
    old = zarr.create_array(store=str(tmp_path / "job/old"), shape=(0, 29), dtype="f8",
                            chunks=(0, 29))
    old.attrs.update({"axes": axes, artifacts.ALL_CHUNKS: True})
    assert artifacts.read_array(tmp_path, "job/old").shape == (0, 29)


def test_a_slice_is_streamed_a_row_at_a_time_and_equals_the_download(sqlite_service):
    """Found by probing (2027-01): the slice of a 3163 × 3163 table (10⁷ values, 188 MiB of
    JSON) was built as one validated SliceOut of Python objects: 790 MB of the API's memory
    above its 40 MB plane (107 MB streamed), while format=json stops at 10⁶ elements."""
    import io

    from tests.conftest import LINEAR_MIN_TIME, wait_status

    spec = {**LINEAR_MIN_TIME, "grid": {**LINEAR_MIN_TIME["grid"], "divisions": [301, 211]},
            "max_iterations": 5}
    with sqlite_service.client() as http:
        job_id = http.post("/v1/jobs", json=spec).json()["id"]
        assert wait_status(http, job_id, {"succeeded", "failed"})["status"] == "succeeded"
        whole = np.load(io.BytesIO(http.get(f"/v1/jobs/{job_id}/artifacts/time").content))
        for axes in ("0,1", "x1,x0"):
            response = http.get(f"/v1/jobs/{job_id}/artifacts/time/slice", params={"axes": axes})
            assert response.status_code == 200 and "content-length" not in response.headers
            body = response.json()
            want = whole if axes == "0,1" else whole.T
            values = np.array([[np.inf if v is None else v for v in row] for row in body["values"]])
            np.testing.assert_array_equal(values, np.where(np.isfinite(want), want, np.inf))
            finite = want[np.isfinite(want)]
            assert body["min"] == float(finite.min()) and body["max"] == float(finite.max())
            assert len(body["coords"]["x"]) == want.shape[0] and body["component"] is None

"""examples/dask_batch.py, run small on a LocalCluster: the cluster's solutions are the local
ones (skipped without dask.distributed)."""

import importlib.util
import pathlib

import pytest

pytest.importorskip("dask.distributed")

import ctopp  # noqa: E402

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "dask_batch.py"


def load_example():
    spec = importlib.util.spec_from_file_location("dask_batch", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_dask_batch_solves_like_solve_many():
    example = load_example()
    problems, results = example.run(count=24, workers=2, chunk=5, grid_points=201)
    assert len(results) == 24
    assert all(isinstance(r, ctopp.Solution) for r in results)
    local = ctopp.solve_many(problems)
    assert [r.duration for r in results] == [s.duration for s in local]
    # The solutions came back pickled: their trajectories can still be sampled here.
    assert len(results[0].sample(100.0)) > 1

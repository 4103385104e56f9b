"""The same batch calls on a real Dask LocalCluster (2 worker processes) give the in-process arrays."""

from __future__ import annotations

import numpy as np
import pytest

import toolkit
from toolkit.batch import capability_map, kinematics_batch, solve_ik_batch, workspace_map
from toolkit.batch.sweep import load_sweep, run_sweep

from .conftest import random_q

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    with (
        distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


def test_maps_and_ik_on_the_cluster_equal_in_process(client, phantom):
    q = random_q(phantom, 40_000, seed=21)  # three tasks: both workers get some
    remote = kinematics_batch(phantom, q, ("position", "jacobian", "gravity"), client=client)
    local = kinematics_batch(phantom, q, ("position", "jacobian", "gravity"))
    assert all(np.array_equal(remote[k], local[k]) for k in local)
    cap = capability_map(phantom, q[:5000], direction=[0, 0, 1], client=client)
    assert np.array_equal(
        cap["isotropic"], capability_map(phantom, q[:5000], direction=[0, 0, 1])["isotropic"]
    )
    targets = remote["position"][:300]
    starts = random_q(phantom, 300, seed=22)
    a, b = solve_ik_batch(phantom, targets, starts, client=client), solve_ik_batch(phantom, targets, starts)
    assert (
        np.array_equal(a.q, b.q) and np.array_equal(a.status, b.status) and np.array_equal(a.error, b.error)
    )
    assert a.converged.all()


def test_streaming_map_and_sweep_on_the_cluster_equal_in_process(client, tmp_path):
    omni = toolkit.load_robot("omni")  # its URDF travels with its YAML
    a = workspace_map(omni, 60_000, chunk=10_000, voxel=0.01, client=client)
    b = workspace_map(omni, 60_000, chunk=10_000, voxel=0.01)
    assert np.array_equal(a.counts, b.counts) and a.volume == b.volume and a.kept == b.kept
    f = tmp_path / "s.yaml"
    f.write_text(
        "robot: phantom\nparameters: {L2: {values: [0.12, 0.134]}, theta3.upper: {values: [2.0, 3.0]}}\n"
        "criterion: {kind: gci}\nsamples: 2000\n"
    )
    sweep = load_sweep(f)
    remote, local = run_sweep(sweep, client=client), run_sweep(sweep, workers=1)
    assert np.array_equal(remote.criterion, local.criterion) and remote.reference == local.reference


def test_a_client_of_the_wrong_kind_is_refused(phantom):
    with pytest.raises(toolkit.ToolkitError, match="client: expected a distributed.Client"):
        kinematics_batch(phantom, np.zeros((1, 3)), client=42)

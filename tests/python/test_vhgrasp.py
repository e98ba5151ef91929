"""The Python module against the C++ tools: a plan from an array equals vhgrasp-plan's on the same cloud and seed,
every stage runs on arrays, errors raise the right exception, a touch callback is called, and the GIL is released
while a plan runs. Run by ctest (python.module) with VHGRASP_BIN and VHGRASP_DATA set."""
import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import vhgrasp

BIN = os.environ["VHGRASP_BIN"]
DATA = os.environ["VHGRASP_DATA"]
SCENE = os.path.join(DATA, "scenes", "tabletop_box_cylinder.pcd")


@pytest.fixture(scope="module")
def plan_from_tool():
    out = subprocess.run([os.path.join(BIN, "vhgrasp-plan"), SCENE, "--hypotheses", "4", "--json", "--top", "1000",
                          "--seed", "3", "--method", "baseline", "--quiet"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_a_plan_from_a_path_and_from_an_array_equals_the_tools(plan_from_tool):
    p = vhgrasp.Pipeline("armar6", hypotheses=4)
    from_path = p.plan(SCENE, seed=3)
    tool = plan_from_tool["grasps"]
    assert from_path["scorer"] == "baseline"
    assert len(from_path["grasps"]) == len(tool) > 0
    for a, b in zip(from_path["grasps"], tool):
        assert a["planner"] == b["planner"] and a["preshape"] == b["preshape"]
        assert a["score"] == pytest.approx(b["score"], abs=1e-12)
        np.testing.assert_allclose(a["pose_C"], np.array(b["pose"]), atol=1e-9)
    # The same cloud as an (N, 3) array, float32 and float64, NaN rows dropped as the PCD reader drops them.
    cloud = vhgrasp.read_cloud(SCENE)
    assert cloud.dtype == np.float32 and cloud.shape[1] == 3 and len(cloud) > 10000
    seg = vhgrasp.segment(cloud)
    assert seg["object_C"].shape[1] == 3 and seg["object_C"].shape[0] > 300
    with_nan = np.vstack([cloud.astype(np.float64), [[np.nan, 0, 0]]])
    from_array = p.plan(with_nan, seed=3)
    assert [g["score"] for g in from_array["grasps"]] == [g["score"] for g in from_path["grasps"]]
    assert set(from_path["timings_ms"]) >= {"S1", "S3", "S5", "S6"}


def test_the_stages_on_arrays():
    # A 5 cm sphere's points and normals: the GPIS is zero on it, positive inside, negative outside.
    rng = np.random.default_rng(1)
    n = rng.normal(size=(80, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    model = vhgrasp.fit_gpis(0.05 * n, normals=n)
    mean, var, grad = model.predict(np.array([[0, 0, 0], [0.05, 0, 0], [0.2, 0, 0]], dtype=np.float64))
    assert mean[0] > 0 and abs(mean[1]) < 0.05 and mean[2] < 0 and var.shape == (3,) and grad.shape == (3, 3)
    v, f = vhgrasp.mesh(model, resolution_m=0.01)
    assert v.shape[1] == 3 and f.shape[1] == 3 and len(f) > 50
    r = np.linalg.norm(v, axis=1)
    assert abs(np.median(r) - 0.05) < 0.01
    hand = vhgrasp.HandModel.load("parallel_jaw")
    assert hand.name == "parallel_jaw" and hand.aperture_m == pytest.approx(0.08)
    # The ground truth: the 8 cm jaw closing on a 3 cm-radius sphere from the side holds; 30 cm away it
    # touches nothing.
    small = vhgrasp.fit_gpis(0.03 * n, normals=n)
    v, f = vhgrasp.mesh(small, resolution_m=0.005)
    side = np.eye(4)
    side[:3, 0], side[:3, 1], side[:3, 2] = [0, 0, -1], [0, 1, 0], [1, 0, 0]  # approach +x, closing along y
    side[:3, 3] = [-0.03, 0, 0]
    far = side.copy()
    far[:3, 3] = [-0.3, 0, 0]
    res = vhgrasp.evaluate(v, f, [side, far], hand="parallel_jaw", perturbations=10)
    assert res[0]["force_closure"] and res[0]["p_g"] >= 0.8 and res[0]["contacts"] >= 2, res[0]
    assert res[1]["p_g"] == 0 and not res[1]["force_closure"] and res[1]["contacts"] == 0, res[1]


def test_options_are_vhgrasp_plans_flags_with_its_checks():
    # Any of vhgrasp-plan's pipeline flags, with its own range checks and messages.
    p = vhgrasp.Pipeline("armar6", hypotheses=3, free_space=False, symmetry=False, segmentation="euclidean",
                         planners=["surface"], max_closings=200, method="baseline")
    r = p.plan(SCENE, seed=1)
    assert {g["planner"] for g in r["grasps"]} <= {"surface", "top"} and r["scorer"] == "baseline"
    with pytest.raises(ValueError, match="segmentation"):
        vhgrasp.Pipeline("armar6", segmentation="watershed")
    with pytest.raises(ValueError, match="free_space_rows = 2000"):
        vhgrasp.Pipeline("armar6", free_space_rows=2000)


def test_errors_raise_the_right_exception_naming_what_is_wrong():
    with pytest.raises(ValueError, match="hypothesis"):
        vhgrasp.Pipeline("armar6", hypothesis=3)
    with pytest.raises(ValueError, match="hypotheses = 0"):
        vhgrasp.Pipeline("armar6", hypotheses=0).plan(SCENE)
    with pytest.raises(OSError, match="no_such_hand"):
        vhgrasp.HandModel.load("no_such_hand")
    with pytest.raises(ValueError, match=r"expected an \(N, 3\) array"):
        vhgrasp.fit_gpis(np.zeros((4, 2)))
    with pytest.raises(OSError):
        vhgrasp.Pipeline("armar6").plan("/no/such/scene.pcd")


def test_a_touch_callback_is_called_and_its_contact_reaches_the_estimate():
    calls = []

    def touch(target, approach):
        calls.append((np.array(target), np.array(approach)))
        return np.array(target) + 0.005 * np.array(approach)

    p = vhgrasp.Pipeline("armar6", hypotheses=2, touches=1)
    r = p.plan(SCENE, seed=1, touch=touch)
    assert len(calls) == 1 and np.isclose(np.linalg.norm(calls[0][1]), 1.0)
    untouched = vhgrasp.Pipeline("armar6", hypotheses=2).plan(SCENE, seed=1)
    assert r["report"] != untouched["report"], "the touch did not reach the estimate"
    with pytest.raises(ValueError, match="no touch function"):
        p.plan(SCENE)


def test_a_simulated_scene_is_vhgrasp_sims():
    mesh = os.path.join(DATA, "objects", "box_003.ply")
    s = vhgrasp.simulate_scene(mesh, seed=3, touches=1)
    assert s["cloud"].shape[1] == 3 and len(s["cloud"]) > 1000
    assert s["contacts"].shape == (1, 3)
    t = s["truth"]
    assert t["vertices_C"].shape[1] == 3 and t["faces"].shape[1] == 3 and t["T_C_object"].shape == (4, 4)
    # The touch lies on the true surface: within a few millimetres of a true vertex.
    d = np.min(np.linalg.norm(t["vertices_C"] - s["contacts"][0], axis=1))
    assert d < 0.01, d
    again = vhgrasp.simulate_scene(mesh, seed=3, touches=1)
    np.testing.assert_array_equal(again["cloud"], s["cloud"])


def test_the_gil_is_released_while_a_plan_runs():
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    p = vhgrasp.Pipeline("armar6", hypotheses=4, threads=1)
    t.start()
    start = time.perf_counter()
    p.plan(SCENE, seed=2)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    assert end - start > 0.1 and len(during) > 20, (end - start, len(during))


def test_the_example_of_docs_python_md_runs():
    import re
    doc = open(os.path.join(DATA, "..", "docs", "python.md")).read()
    code = re.search(r"```python\n(.*?)```", doc, re.S).group(1)
    here = os.getcwd()
    os.chdir(os.path.join(DATA, ".."))
    try:
        scope = {}
        exec(compile(code, "docs/python.md", "exec"), scope)
        assert scope["best"]["score"] == scope["result"]["grasps"][0]["score"]
        assert len(scope["touched"]["grasps"]) > 0
    finally:
        os.chdir(here)

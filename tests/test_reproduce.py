"""`reproduce` plumbing: tasks, polydisperse relabelling, the report's comparison table."""

import importlib.util
import json
import sys

import pytest

from particlebed import reproduce as rp
from particlebed.errors import ParameterError
from particlebed.report import polydisperse_table
from study_stubs import TINY_REPRODUCE


def _fake_task(task):
    structure = "dem_poly" if task.polydisperse else task.structure
    rows = [
        {
            "structure": structure,
            "diameter_m": task.diameter_m,
            "temperature_K": 300.15,
            "pressure_Pa": 101325.0,
            "packing_density": 0.55 if task.polydisperse else 0.57,
            "coordination_number": 4.5,
            "k_eff_W_mK": 0.2 if task.polydisperse else 0.21,
        }
    ]
    return rows, {structure: {"packing_density": rows[0]["packing_density"]}}, {"dem": 1.0}


def test_tasks_cover_the_paper_grid():
    study, dem = rp.task_configs(rp.ReproduceTask(23e-6, True, False, "x"))
    assert len(study.temperatures_K) == 7 and len(study.pressures_Pa) == 3
    assert study.vacuum_row and study.structures == ("dem",)
    assert dem.diameter_std_m == pytest.approx(2.7e-6) and dem.n_particles == 4500
    assert dem.dt_fraction == 0.1  # the reference deck's time step
    quick, quick_dem = rp.task_configs(rp.ReproduceTask(330e-6, False, True, "x"))
    assert quick.structures == ("dem", "sc") and quick.resolution == "quick"
    assert quick_dem.dt_fraction == 0.15 and quick_dem.n_particles == 1000


def test_reproduce_collects_every_bed(tmp_path):
    """Every structure of every bed is one task (a bed's DEM cube and SC cell run side by
    side); the rows of all of them come back."""
    with rp.use_stages(rp.ReproduceStages(run=_fake_task)):
        res = rp.reproduce(tmp_path, quick=True, polydisperse=True, workers=1, progress=False)
    assert len(res.rows) == 9  # 3 beds x (dem, sc) + 3 polydisperse beds x dem
    assert {r["structure"] for r in res.rows} == {"dem", "sc", "dem_poly"}
    assert set(res.structures) == set(rp.PAPER_D)
    table = polydisperse_table(res.rows)
    assert table.count("\n") == 5 and "-4.8" in table  # 0.2 / 0.21 - 1


def test_bad_options(tmp_path):
    with pytest.raises(ParameterError, match="workers"):
        rp.reproduce(tmp_path, workers=0)
    if importlib.util.find_spec("distributed") is None:
        with pytest.raises(ParameterError, match="dask"):
            rp.reproduce(tmp_path, dask_address="tcp://127.0.0.1:8786")


def test_the_pool_gives_the_rows_of_one_process(tmp_path):
    """With workers > 1 the pours are pool tasks on one numba thread each and a bed's cube
    starts once its bed is poured (reproduce._run_tasks); the rows are those of one process
    (pour on this process's threads, then the cube and the SC cell), to the last bit."""
    one = rp.reproduce(tmp_path / "one", workers=1, **TINY_REPRODUCE)
    pool = rp.reproduce(tmp_path / "pool", workers=2, **TINY_REPRODUCE)
    assert len(pool.rows) == 4  # (dem, sc) x (760 Torr + the 0.01 Torr row)
    assert json.dumps(pool.rows, sort_keys=True) == json.dumps(one.rows, sort_keys=True)
    assert "pour_D330um" in pool.timings_s  # poured as a task of the pool


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_pool_workers_end_at_once_when_the_block_fails():
    """Ctrl-C (or SIGTERM through the CLI, or a task's error) while the pool's tasks run ends
    its worker processes at once instead of waiting for the tasks."""
    import multiprocessing
    import time
    from concurrent.futures import ProcessPoolExecutor

    spawn = multiprocessing.get_context("spawn")
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        with ProcessPoolExecutor(2, mp_context=spawn) as pool, rp._workers_end_with(pool):
            futures = [pool.submit(time.sleep, 120) for _ in range(2)]
            while not all(f.running() for f in futures) and time.perf_counter() - t0 < 60:
                time.sleep(0.05)
            pids = list(pool._processes)
            raise KeyboardInterrupt
    assert time.perf_counter() - t0 < 60
    # asked of the system: the pool's manager thread may reap a worker before the Process
    # object does, which then says "started" for ever
    assert len(pids) == 2 and not [p for p in pids if _running(p)]


def _running(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_ends_reproduce_and_its_workers(tmp_path):
    """`particlebed reproduce` killed with SIGTERM ends its pool workers and says so (exit
    status 143); before, the workers went on pouring and meshing on their own."""
    import signal
    import subprocess
    import time

    script = "import sys; from particlebed.cli.main import main; sys.exit(main())"
    args = ["reproduce", "--quick", "--workers", "2", "--out", str(tmp_path / "out")]
    p = subprocess.Popen([sys.executable, "-c", script, *args], stderr=subprocess.PIPE, text=True)
    children: set[int] = set()
    try:
        t0 = time.perf_counter()
        while len(children) < 3 and time.perf_counter() - t0 < 60:  # 2 workers + the tracker
            time.sleep(0.2)
            try:
                with open(f"/proc/{p.pid}/task/{p.pid}/children") as fh:
                    children |= {int(c) for c in fh.read().split()}
            except OSError:
                break
        time.sleep(2.0)  # the workers have started their pours
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 143 and "particlebed: terminated" in err
    assert len(children) >= 2
    time.sleep(1.0)
    assert not [c for c in children if _running(c)]


def test_a_diameter_given_twice_is_refused(tmp_path):
    """Duplicates are refused the same way for T, P, structures and diameters."""
    with pytest.raises(ParameterError, match="diameters.*each value once"):
        rp.reproduce(tmp_path, diameters=(330e-6, 330e-6), workers=1)

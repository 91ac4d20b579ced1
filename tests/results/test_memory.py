"""The writer's memory does not grow with the number of steps (Python allocations; the
process RSS, HDF5's own memory included, is measured by bench/bench_results_memory.py)."""

import gc
import tracemalloc

from fem import Linear, Model
from fem.recorders import NodeRecorder
from fem.responses import NODAL
from fem.results import ResultsWriter

NODES = 60


def chain() -> Model:
    m = Model(ndm=2)
    for i in range(NODES):
        m.node(i + 1, 100.0 * i, 0.0)
    m.fix(1)
    for i in range(1, NODES):
        m.element("elastic_beam_2d", i, (i, i + 1), E=200.0, A=1e4, Iz=1e8)
    m.pattern("p", series=Linear()).load(NODES, fy=1.0)
    m.response("tip", lambda s: s.disp(NODES, "uy"), units="mm")
    return m


def test_memory_stays_flat_while_rows_accumulate(tmp_path):
    m = chain()
    d = m.domain()
    row_bytes = NODES * 3 * len(NODAL) * 8  # 7.2 kB per step
    with ResultsWriter(tmp_path / "m.h5", m, [NodeRecorder("all", NODAL)], flush_every=50) as w:
        def steps(k0, n):
            for k in range(k0, k0 + n):
                d.committed.time = 0.001 * k
                d.step_info = {"step": k, "time": d.committed.time, "dt": None,
                               "iterations": 1}
                w.record(d)

        steps(1, 300)  # buffers and HDF5 caches reach their working size
        tracemalloc.start()
        try:
            gc.collect()  # h5py selections form reference cycles; count what is kept
            before = tracemalloc.take_snapshot()
            steps(301, 2000)
            gc.collect()
            grown = sum(s.size_diff for s in tracemalloc.take_snapshot().compare_to(
                before, "filename"))
        finally:
            tracemalloc.stop()
    assert w.rows == 2300
    # keeping the rows would take 2000 x 7.2 kB = 14.4 MB; allow 1 % of that (seen: ~20 kB)
    assert grown < 0.01 * 2000 * row_bytes, grown

"""Public openseespy example scripts (tests/data/opensees/SOURCES.md) run under real OpenSees
and under fem.opensees with only the import changed: displacements, forces and periods agree.

Elastic models, so both programs solve the same linear equations: the claim is 1e-6 relative
(the issue's); measured <= 1.8e-14, asserted 1e-10."""

from __future__ import annotations

import numpy as np
import pytest

import fem.opensees

REL = 1e-10  # measured: <= 1.8e-14 on these scripts (PortalFrame2d eigenvalues)


def _both(run_example, openseespy, tmp_path, name):
    (tmp_path / "os").mkdir()
    (tmp_path / "fem").mkdir()
    real = run_example(name, "openseespy.opensees", tmp_path / "os")
    ours = run_example(name, "fem.opensees", tmp_path / "fem")
    return real, ours


def _all_displacements(ops, tags):
    return np.array([ops.nodeDisp(t) for t in tags])


def _close(a, b, rel=REL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.max(np.abs(b))
    assert np.max(np.abs(a - b)) <= rel * scale, (a, b)


def test_elastic_truss(run_example, openseespy, tmp_path):
    real, ours = _both(run_example, openseespy, tmp_path, "ElasticTruss.py")
    tags = list(fem.opensees._model().nodes)
    _close(_all_displacements(fem.opensees, tags), _all_displacements(openseespy, tags))
    # the script's own reference values (its Passed! check)
    assert ours["ux"] == pytest.approx(0.53009277713228375450, rel=1e-12)
    assert ours["uy"] == pytest.approx(-0.17789363846931768864, rel=1e-12)
    for e in (1, 2, 3):
        _close(fem.opensees.eleForce(e), openseespy.eleForce(e))


def test_portal_frame_2d(run_example, openseespy, tmp_path):
    real, ours = _both(run_example, openseespy, tmp_path, "PortalFrame2d.py")
    _close(ours["eigenValues"], real["eigenValues"])
    periods = 2 * np.pi / np.sqrt(ours["eigenValues"])
    # SAP2000's periods, printed by the script (4 digits)
    np.testing.assert_allclose(periods, [1.2732, 0.4313, 0.2420, 0.1602, 0.1190, 0.0951,
                                         0.0795], atol=6e-5)
    tags = list(fem.opensees._model().nodes)
    _close(_all_displacements(fem.opensees, tags), _all_displacements(openseespy, tags))
    assert fem.opensees.nodeDisp(22, 1) == pytest.approx(1.45076, abs=5e-6)  # SAP2000
    _close(fem.opensees.eleResponse(1, "forces"), openseespy.eleResponse(1, "forces"))


def test_eigen_two_storey_frame(run_example, openseespy, tmp_path):
    real, ours = _both(run_example, openseespy, tmp_path, "EigenAnal_twoStoreyFrame1.py")
    _close(ours["T"], real["T"])
    _close(ours["lamb"], real["lamb"])
    # the script's own reference values (its Passed! check, 1e-12 absolute)
    np.testing.assert_allclose(ours["T"], [0.628538768190688, 0.2359388635361575], atol=1e-12)
    for mode in (1, 2):
        shape = [fem.opensees.nodeEigenvector(n, mode, 1) for n in (3, 5)]
        other = [openseespy.nodeEigenvector(n, mode, 1) for n in (3, 5)]
        assert shape[0] / shape[1] == pytest.approx(other[0] / other[1], rel=REL)
    assert ours["f11"] / ours["f21"] == pytest.approx(0.3869004256389493, abs=1e-12)
    assert ours["f12"] / ours["f22"] == pytest.approx(-1.2923221761110006, abs=1e-12)

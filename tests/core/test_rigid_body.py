"""Property: no element type deforms when its nodes follow a random small rigid-body motion
of a master node through the constraint transformation (`Model.rigid_beam`, exact
u_s = u_m + theta_m x r, with arms in every direction): the motion, added to deformed and
near-kink states of the element, changes no resisting force."""

from importlib.metadata import entry_points

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fem import Model, registry, testing

TYPES = sorted(ep.name for ep in entry_points(group=registry.ENTRY_POINT_GROUP))
CASES = [(name, ndm, ndf) for name in TYPES for ndm, ndf in testing.supported_dims(name)]

coordinate = st.floats(-2000.0, 2000.0, allow_nan=False)
unit = st.floats(-1.0, 1.0, allow_nan=False)


@pytest.mark.parametrize("name,ndm,ndf", CASES)
@settings(max_examples=20, deadline=None)
@given(master=st.tuples(coordinate, coordinate, coordinate),
       motion=st.tuples(*[unit] * 6), rate=st.tuples(*[unit] * 6))
def test_rigid_motion_through_constraints_deforms_no_element(name, ndm, ndf, master, motion,
                                                             rate):
    cls = registry.get(name)
    coords, params, scale = cls.example(ndm)
    m = Model(ndm=ndm, ndf=ndf)
    m.node(100, *master[:ndm])
    for i, xyz in enumerate(np.asarray(coords, float), start=1):
        m.node(i, *xyz)
        m.rigid_beam(100, i)
    m.element(name, 1, tuple(range(1, cls.nodes_per_element + 1)), **params)
    d = m.domain()
    # the master's DOFs are the only free ones: translations of the element's scale, rotations
    # that move the element's nodes by about as much (none for a type with P-Delta terms,
    # rotation_invariant = False)
    size = max(float(np.max(np.abs(np.subtract(coords, master[:ndm])))), 1.0)
    per_dof = np.array([scale] * ndm + [scale / size * cls.rotation_invariant] * (ndf - ndm))
    index = [m.dof_names.index(d.label.node_dof(i)[1]) for i in range(d.nfree)]
    d.set_trial(per_dof[index] * np.array(motion)[index],
                per_dof[index] * np.array(rate)[index])
    u_rigid, v_rigid = d.U[d.group_dofs[0]], d.V[d.group_dofs[0]]
    group = d.groups[0]
    states = testing.trial_states(cls, ndm, group.nedof, scale)
    testing.assert_rigid_invariant(group, states, u_rigid, v_rigid,
                                   testing.force_scale(group, states))

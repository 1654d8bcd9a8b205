"""Model layer: geometry, URDF, kinematics, the closed-chain state and dynamics, actuator, nominal model.

Nothing here knows about plants, simulation or controllers. The public names are
re-exported from :mod:`stewart_pin`; the modules, from the bottom up:

- :mod:`.rotations` -- ``R(q)``, the rpy rate map ``E`` and its derivative (one place each);
- :mod:`.geometry`, :mod:`.urdf_writer`, :mod:`.urdf_loader` -- a platform's description;
- :mod:`.kinematics` -- leg lengths, ``J``, ``Jdot``, forward kinematics, workspace checks;
- :mod:`.velocity_map` -- the compiled kernels for ``S``, ``Sdot`` and the reductions;
- :mod:`.state` -- :class:`ClosedChainState`, everything one ``(q, qd)`` determines;
- :mod:`.dynamics` -- Eq. 18-19 on a Pinocchio model; :mod:`.platform` -- the user's object;
- :mod:`.actuator` (Eq. 20-21), :mod:`.nominal` (Eq. 22), :mod:`.workspace`, :mod:`.validation`.
"""

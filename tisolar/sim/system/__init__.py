"""The per-instance equations of the spacecraft, one physics per module, as Taichi functions
over a batch's Model (parameters), State (what evolves) and Workspace (scratch).

- :mod:`.thermal_column` — the through-thickness FEM of every panel element and the
  element thermal loads it gives the structure;
- :mod:`.joint` — the revolute and fixed constraint rows, and the clearance joint: contact
  force, its tangent, impact memory and Archard wear;
- :mod:`.hinge` — torsional spring and BISTOP latch on the deployment angle;
- :mod:`.controller` — the controller's reference trajectory, the PD force and the drive;
- :mod:`.assembly` — the Newton system as a sequence of short steps over the above;
- :mod:`.initial` — the reference configuration and the reset of an instance;
- :mod:`.recorder` — output channels (by name, from :data:`tisolar.sim.dims.OUTPUT_NAMES`),
  running metrics and the energy/momentum invariants.

:class:`tisolar.sim.integrator.GeneralizedAlpha` composes them and keeps the time scheme.
"""

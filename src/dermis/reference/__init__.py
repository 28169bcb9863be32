"""Path-traced references and how close the real-time techniques come to them.

* :mod:`.mitsuba_scene`: a dermis scene as a Mitsuba 3 scene (rough dielectric around a scattering
  medium), path traced into a reference (Mitsuba is the optional extra ``dermis[reference]``).
* :mod:`.scenes`: the canonical scenes (sphere, slab, default head, real head; front, side, back light).
* :mod:`.compare`: the real-time modes, FLIP and relative L1 against a reference, and their cost.

Nothing here imports Mitsuba or GL until a function needs it.
"""


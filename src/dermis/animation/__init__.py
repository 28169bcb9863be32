"""The animated actor: what deforms a mesh (morph targets, a skin, a node tree with its animations),
the pose it takes at one moment, and the deformation itself (rig.deform, the reference the GPU's is
tested against)."""

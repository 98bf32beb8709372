"""The one frame of every input and output: the skull frame, right-handed, x anterior, y left,
z superior, in mm; points are displacements of the lower incisor from its rest position (the
intercuspal position) unless a name says otherwise. Inside the code the same frame in SI (m)."""

#: the frame as result folders, tables and meshes record it
FRAME = "skull: x anterior, y left, z superior; mm, displacement of the lower incisor from rest"

#: the columns of the lower incisor's displacement from rest [mm] in every table
INCISOR_COLUMNS = ("incisor_x_mm", "incisor_y_mm", "incisor_z_mm")

#: the coordinate axes (of x, y, z) of each anatomical projection
PLANES: dict[str, tuple[int, int]] = {
    "sagittal": (0, 2),  # (x, z)
    "frontal": (1, 2),  # (y, z)
    "horizontal": (0, 1),  # (x, y)
}

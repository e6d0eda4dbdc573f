"""The viewer: problems and plans as trimesh meshes in meshcat, live, as a page, a PNG or a mesh file."""

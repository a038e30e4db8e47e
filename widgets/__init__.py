"""Qt and VTK views of the model: VTK scene building (scene_vtk), headless rendering (offscreen)."""

"""Open a microcolony run in ParaView: every sphere as a glyph scaled by its radius and coloured
by its height above the glass, the cells as tubes along their polylines, played over the run.

    pvpython examples/paraview/colony.py out/colony.pvd            # interactive window
    pvpython examples/paraview/colony.py out/colony.pvd --save movie.png
                                                                  # one PNG per frame, offscreen

(`out/colony.pvd` comes from `microcolony run --vtk-every 5`.) In the ParaView GUI:
View > Python Shell > Run Script, or the steps of docs/paraview.md by hand.
"""

import sys

from paraview.simple import (
    ColorBy, GetActiveViewOrCreate, GetAnimationScene, GetColorTransferFunction, Glyph,
    Interact, PVDReader, Render, ResetCamera, SaveAnimation, Show, Tube,
)

pvd = sys.argv[1] if len(sys.argv) > 1 else "out/colony.pvd"
save = sys.argv[sys.argv.index("--save") + 1] if "--save" in sys.argv else None

colony = PVDReader(FileName=pvd)

# Spheres: the Sphere glyph has radius 0.5, so a scale factor of 2 times the `radius` array
# (µm) gives every sphere its true radius.
spheres = Glyph(Input=colony, GlyphType="Sphere")
spheres.ScaleArray = ["POINTS", "radius"]
spheres.ScaleFactor = 2.0
spheres.GlyphMode = "All Points"
spheres.GlyphType.ThetaResolution = 16
spheres.GlyphType.PhiResolution = 12

view = GetActiveViewOrCreate("RenderView")
shown = Show(spheres, view)
ColorBy(shown, ("POINTS", "height"))
height = GetColorTransferFunction("height")
height.ApplyPreset("Viridis (matplotlib)", True)
# Heights in µm: 0 on the glass; the invasion threshold (run.invasion_gap) is 0.7 µm.
height.RescaleTransferFunction(0.0, 0.7)
shown.SetScalarBarVisibility(view, True)

# Cells: tubes along each cell's polyline (hidden; tick it in the Pipeline Browser).
tubes = Tube(Input=colony)
tubes.Radius = 0.7
tubes.NumberofSides = 12

view.CameraPosition = [0, -60, 80]
view.CameraViewUp = [0, 0, 1]
ResetCamera(view)

scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
scene.GoToLast()
Render(view)

if save:
    SaveAnimation(save, view, ImageResolution=[1280, 960])
else:
    Interact(view)

version: 1
objects:
  - name: tetra
    mesh: meshes/tetra.obj
    unit: m
    mass_kg: 0.1
    material: metallic
    color_srgb: [0.5, 0.5, 0.5]
    friction: 0.5
    restitution: 0.1
    weight: 2
  - name: tetra_mm
    mesh: meshes/tetra.obj
    unit: mm
    density_kg_m3: 900

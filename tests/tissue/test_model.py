def test_a_material_change_does_not_show_on_the_model_it_came_from():
    from tissue import Material, box_lattice
    from tissue.builder import apply_material

    model = box_lattice((3, 3, 3))
    before = dict(model.metadata)
    changed = apply_material(model, Material(stiffness=(50.0, 50.0, 50.0)))
    assert changed.metadata["material"].stiffness == (50.0, 50.0, 50.0)
    assert model.metadata == before

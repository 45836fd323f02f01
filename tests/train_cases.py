"""Case-file text of a two-stage train (32/96 then 48/80, module 2 mm) shared by the train tests."""

STAGE = """
[[stage]]
teeth = [{z1}, {z2}]
module = 0.002
pressure_angle_deg = 20.0
face_width = 0.020
young = 2.06e11
poisson = 0.3
bore_radius = [0.010, 0.020]
"""
TWO_STAGES = STAGE.format(z1=32, z2=96) + STAGE.format(z1=48, z2=80)

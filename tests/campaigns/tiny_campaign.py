"""The tiny campaign text shared by the campaign tests."""

TINY = """
name = "tiny"
scenario = "paper"
controllers = ["di-pd", "pid"]
runs = {runs}
seed = 11
[parameters]
"current.speed_m_s" = {{dist = "uniform", low = 0.0, high = 0.3}}
current.direction_from_deg = {{dist = "uniform", low = 0.0, high = 360.0}}
"waves.significant_height_m" = {{dist = "choice", values = [0.1, 0.3]}}
[scenario_overrides]
trajectory.radius_m = 3.0
trajectory.cruise_speed_m_s = 1.0
"controller.name" = "di-pd"
"""

"""The compact 6-DOF motion platform: Table 1 limits, the MuJoCo rig, its kinematics and plant.

Knows nothing of motion cueing. Main entry points: :data:`platform_model.limits.TABLE_1`,
:class:`platform_model.plant.PlatformPlant`, :class:`platform_model.config.PlantConfig`.
"""

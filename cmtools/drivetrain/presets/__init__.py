"""Drivetrain presets shipped with cmtools (TOML files); see :func:`cmtools.drivetrain.list_presets`."""

"""The sensors (laser sway sensors, noise) and the actuator (action mapping, delay, 10 Hz filter, clip)."""

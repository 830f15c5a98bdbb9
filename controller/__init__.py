"""Controllers that command the actuator's valve current from the sensors."""

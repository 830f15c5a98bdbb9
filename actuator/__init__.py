"""Actuators between body and axle: the linear electrohydraulic model of eq. 4.4."""

"""Actuators between body and axle, with the same connectors (``connectors``): the linear
electrohydraulic model of eq. 4.4 (``linear_actuator``) and the physical valve and ram of
ch. III (``hydraulic_actuator``, sized from a linear one by ``hydraulic_sizing``)."""

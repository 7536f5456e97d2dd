"""MAVLink parameters: declarations (definitions), the typed store (store) and the PARAM_*
protocol of one component (protocol)."""

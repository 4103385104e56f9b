"""QP solving shared by the IK and the force allocation: exact enumerations and backends by name."""

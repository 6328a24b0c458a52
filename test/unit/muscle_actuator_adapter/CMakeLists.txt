# placeholder: filled in by the owner of test/unit/muscle_actuator_adapter

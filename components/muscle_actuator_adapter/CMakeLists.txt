# placeholder: filled in by the owner of components/muscle_actuator_adapter

# placeholder: filled in by the owner of test/unit/vehicle_can_adapter

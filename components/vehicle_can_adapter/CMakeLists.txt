# placeholder: filled in by the owner of components/vehicle_can_adapter

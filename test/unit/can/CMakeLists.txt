# placeholder: filled in by the owner of test/unit/can

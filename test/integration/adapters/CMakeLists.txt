# placeholder: filled in by the owner of test/integration/adapters

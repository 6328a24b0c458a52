# placeholder: filled in by the owner of test/e2e

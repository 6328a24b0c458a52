# placeholder: filled in by the owner of components/controller

# placeholder: filled in by the owner of tools/ddcctl

# placeholder: filled in by the owner of tools/ddc_can

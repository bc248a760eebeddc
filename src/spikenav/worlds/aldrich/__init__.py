"""The Aldrich Park twin: the park rebuilt from the authors' learned network (:mod:`.twin`), fitted (:mod:`.fit`) and driven (:mod:`.world`)."""

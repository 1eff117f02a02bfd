"""The switched frontal dynamics (contacts, impact, constraint) and the single-stance plant."""

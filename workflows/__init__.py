"""hydrosph.workflows"""

"""hydrosph.validation"""

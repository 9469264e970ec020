"""elastomer"""

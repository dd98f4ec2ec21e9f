<robot name="hollow">
</robot>
